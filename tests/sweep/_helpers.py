"""Shared pieces of the sweep tests: a small tensorial scene and a bitwise comparison."""
from __future__ import annotations

import numpy as np

from tests.conftest import make_scene

# three-leg model, p uniform in [0, p_max] per grain: the p_max sweep of issue 16 ("how does
# var(sigma_zz) depend on p_M?"), small enough for CI: 16 x 8 silo, one batch of 32 realisations
# per point (the resume tests take two batches per point)
SCENE = dict(model={"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 0.5}},
             ensemble={"realisations": 32, "seed": 3, "batch": 32},
             observe={"depths": [4, 8], "histogram": {"bins": 10, "u_max": 4.0},
                      "response": {"depths": [8], "samples": 2}})
VARY = {"model.p.p_max": "0.5:1.0:2", "load.grain_weight": [1.0, 2.0]}


def scene(realisations: int = 32):
    return make_scene(**SCENE).replace(**{"ensemble.realisations": realisations})


def assert_bits_equal(a, b, names=None):
    """Every variable of ``names`` (default: all of ``b``) has the same dims, dtype and bytes in ``a``
    as in ``b``: exact equality, no tolerance (the sweep stores the point's numbers unchanged)."""
    for name in names or list(b.variables):
        va, vb = a[name], b[name]
        assert va.dims == vb.dims, name
        if vb.dtype.kind in "OUS":
            assert va.values.astype(str).tolist() == vb.values.astype(str).tolist(), name
            continue
        assert va.dtype == vb.dtype, (name, va.dtype, vb.dtype)
        assert np.ascontiguousarray(va.values).tobytes() == np.ascontiguousarray(vb.values).tobytes(), name
