"""NumPy bindings of the formulae's free names, and the formulae bound to them.

Every function here works element-wise on arrays, so one call serves a whole
row of a whole batch.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import philox, uniform
from grainstress.formulae.bind import bind_modules
from grainstress.backends.precision import Precision


def _u32(x):
    return np.asarray(x).astype(np.uint32)


def _u64(x):
    return np.asarray(x).astype(np.uint64)


def _lo32(p, a, b):
    """The low word of the product p = a·b (:mod:`grainstress.formulae.philox`)."""
    return _u32(p)


def namespace(precision: str = "float64") -> dict:
    real = Precision(precision).numpy
    return {
        "u32": _u32,
        "u64": _u64,
        "lo32": _lo32,
        "real": lambda x: np.asarray(x).astype(real),
        "log": np.log,
        "exp": np.exp,
        "select": np.where,
        "minimum": np.minimum,
        "floor_int": lambda x: np.floor(x).astype(np.int32),
    }


F64 = bind_modules([philox, uniform], namespace("float64"))
F32 = bind_modules([philox, uniform], namespace("float32"))
philox4x32_10 = F64.philox4x32_10
# run.rng -> the generator (integer-only, the same for both precisions)
PHILOX = {name: getattr(F64, fn) for name, fn in philox.GENERATORS.items()}
u01_f32 = F32.u01_f32
u01_f64 = F64.u01_f64
