"""Warp bindings of the formulae's free names, and the formulae bound to them.

Every formula of :mod:`grainstress.formulae` becomes a generic ``wp.func``
(arguments annotated ``typing.Any``) per precision.  Two Warp-specific
details:

* Python float literals are float32 inside Warp kernels, so formulae wrap
  every literal as ``real(...)``; the closure constants of the kernels are
  wrapped the same way.
* The Philox multipliers and Weyl constants exceed int32, which is how Warp
  types a bare Python int; they are rebound as ``wp.uint32`` constants of the
  same value (the formula text is unchanged).
"""

import typing

import warp as wp

from grainstress.formulae import lattice, observe, philox, qsplit, uniform
from grainstress.formulae.bind import bind_modules

REAL = {"float32": wp.float32, "float64": wp.float64}
# array annotations shared by the kernels: histogram counts (int64), σxz counts (int32), float64 buffers
C3 = wp.array3d(dtype=wp.int64)
I3 = wp.array3d(dtype=wp.int32)
F3 = wp.array3d(dtype=wp.float64)
F4 = wp.array4d(dtype=wp.float64)


@wp.func
def _select(c: bool, a: typing.Any, b: typing.Any):
    return wp.where(c, a, b)


@wp.func
def _floor_int(x: typing.Any):
    return int(wp.floor(x))


@wp.func
def lo32(p: typing.Any, a: typing.Any, b: typing.Any):
    """The low word of the product p = a·b: p truncated (:mod:`grainstress.formulae.philox`)."""
    return wp.uint32(p)


def namespace(precision: str) -> dict:
    return {
        "u32": wp.uint32,
        "u64": wp.uint64,
        "lo32": lo32,
        "real": REAL[precision],
        "log": wp.log,
        "exp": wp.exp,
        "select": _select,
        "minimum": wp.min,
        "floor_int": _floor_int,
        **{name: wp.uint32(getattr(philox, name))
           for name in ("PHILOX_M0", "PHILOX_M1", "PHILOX_W0", "PHILOX_W1")},
    }


def _wrapper(tag: str):
    # One Warp module per binding: the f32 and f64 copies share qualified
    # names, and Warp would otherwise treat the second as a redefinition.
    def wrap(f):
        f.__module__ = f"{f.__module__}.warp_{tag}"
        return wp.func(f)
    return wrap


def _bind(precision: str):
    return bind_modules([philox, uniform, qsplit, lattice, observe], namespace(precision),
                        wrap=_wrapper(precision), annotate=typing.Any)


F = {p: _bind(p) for p in REAL}
"""``F[precision]``: philox, uniform, qsplit, lattice and observe formulae as ``wp.func``."""

O = F["float64"]
"""Observers are evaluated in float64 on every precision (as in the NumPy reference)."""
