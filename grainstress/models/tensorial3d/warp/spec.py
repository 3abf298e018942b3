"""The run-time numbers of the Warp kernels of the 2+1-D tensorial model (:data:`PARAMS`,
:func:`make_params`) and the formulae bound for them (:data:`TF3`).

What the code is specialised on is the :class:`~grainstress.models.tensorial3d.spec.T3Spec`; seed,
tan ψ, spreads, p_M, c0², the noise amplitude, the grain weight, the overload's numbers and the
source travel in the struct, so scenes that differ only in numbers share one compiled module.
"""

import typing

import warp as wp

from grainstress.backends.warp.prims import REAL, namespace
from grainstress.formulae import observe, philox, uniform
from grainstress.formulae.bind import bind_modules
from grainstress.models.tensorial3d.formulae import emission
from grainstress.models.tensorial3d.plan import T3Plan
from grainstress.models.tensorial3d.spec import T3Spec, make_spec


def _wrapper(tag: str):
    # one Warp module per binding (qualified names would otherwise clash with other bindings' copies)
    def wrap(f):
        f.__module__ = f"{f.__module__}.warp_tensorial3d_{tag}"
        return wp.func(f)
    return wrap


TF3 = {p: bind_modules([philox, uniform, emission, observe], namespace(p), wrap=_wrapper(p), annotate=typing.Any)
       for p in REAL}
"""``TF3[precision]``: the formulae the 2+1-D tensorial kernels use, as generic ``wp.func``."""


def _params_struct(real):
    @wp.struct
    class T3Params:
        seed: wp.uint32
        wg: real            # grain weight
        ov_add: real        # uniform: B0; random: mean
        ov_amp: real        # random: A0·√3
        inv_n: real         # 1/n
        two_r: real         # 2τ/a
        tan_psi: real
        two_dh: real        # 2 d_h
        dt: real            # d_t (constant coefficients)
        two_r_eta: real     # 2rη (constant coefficients)
        p_max: real
        c0sq: real
        eta_amp: real       # σ√3
        src_i: int
        src_j: int
    return T3Params


PARAMS = {p: _params_struct(REAL[p]) for p in REAL}


def make_params(plan: T3Plan):
    """The run-time numbers of ``plan``, rounded to the state precision as the NumPy reference does."""
    p = PARAMS[str(plan.precision)]()
    ov = plan.overload
    p.seed = plan.seed
    p.wg = plan.grain_weight
    p.ov_add, p.ov_amp = ov.added, ov.amplitude
    p.inv_n = 1.0 / plan.star.n
    p.two_r = 2.0 * plan.r
    p.tan_psi = plan.tan_psi
    p.two_dh = 2.0 * plan.spread_h
    p.dt = plan.spread_t
    p.two_r_eta = 2.0 * plan.r * plan.c0sq
    p.p_max = plan.p_value
    p.c0sq = plan.c0sq
    p.eta_amp = plan.eta_amp
    p.src_i, p.src_j = plan.response_source, plan.response_source_y
    return p


__all__ = ["T3Spec", "make_spec", "make_params", "PARAMS", "TF3"]
