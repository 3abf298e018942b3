"""What the Warp tensorial kernels are specialised on (:class:`TSpec`), the run-time numbers
(:func:`make_params`) and the formulae bound for them.

:class:`TSpec` holds only what changes the generated code: precision, width,
sides, scheme, the *shape* of every coefficient (kind, law, noise draws, whether
μ/μ' are absent), the p law, the overload kind, the pile and which observers
exist.  Means, amplitudes, clips, tan ψ, seed, correlation lengths, bins and
the source column travel in the :data:`PARAMS` struct, so scenes differing
only in numbers share one compiled module.

Slots of the per-thread accumulator (float64, :mod:`.specs`), in order (the *row* slots,
stored per row of a chunk): profile ``S1, S2`` (sums of F_t - <σzz>_d and its
square) and ``X1, X2`` (of F_x), centroid ``CX`` (Σ g_t·x), outflow ``LL, LR, XL, XR`` (F_t and F_x leaving left/right); then the
histogram slots ``HS1, HS2`` (sums of u - 1, u = σzz/<σzz>_d) and ``VS1, VS2``
(of v = σxz/<σzz>_d), stored per histogram depth.

Draws: ``TSpec.draws`` are the per-grain (column) draws of stream ``STREAM_COEF``, reloaded per block of
K columns; ``TSpec.band`` the band noises (law ``band``), each one draw index and its mode count M, whose
M phases are loaded once per row (:mod:`.band`).  A spec without a band noise has ``band = ()`` and
``antithetic = False``, and its kernels compile none of the band code.
"""

import typing
from dataclasses import dataclass

import warp as wp

from grainstress.formulae import observe, philox, uniform
from grainstress.models.tensorial.formulae import noise
from grainstress.models.tensorial.formulae import observe as observe_tensorial
from grainstress.models.tensorial.formulae import emission as tensorial
from grainstress.formulae.bind import bind_modules
from grainstress.models.tensorial.plan import STREAM_COEF, STREAM_P, TPlan
from grainstress.models.tensorial.scene import COEFFICIENTS
from grainstress.backends.warp.prims import REAL, namespace
from grainstress.backends.warp.specs import SpecBase

SWEEP = "sweep"   # one thread per realisation, all rows of a chunk in one launch
ROWS = "rows"     # one thread per (realisation, strip of columns), one launch per row
REG = "reg"       # SWEEP with the row in registers (narrow silos, models/tensorial/warp/register.py)


def tensor_namespace(precision: str) -> dict:
    """prims' Warp names plus those the noise laws need (as ``kernels/numpy/tensorial.tensor_namespace``)."""
    ns = namespace(precision)
    ns.update({"sqrt": wp.sqrt, "cos": wp.cos, "tan": wp.tan, "maximum": wp.max})
    return ns


def _wrapper(tag: str):
    # one Warp module per binding (qualified names would otherwise clash with prims' copies)
    def wrap(f):
        f.__module__ = f"{f.__module__}.warp_tensorial_{tag}"
        return wp.func(f)
    return wrap


TF = {p: bind_modules([philox, uniform, tensorial, noise, observe, observe_tensorial], tensor_namespace(p),
                      wrap=_wrapper(p), annotate=typing.Any) for p in REAL}
"""``TF[precision]``: the formulae the tensorial kernels use, as generic ``wp.func``."""


@dataclass(frozen=True)
class CoefShape:
    """What the code of one coefficient depends on: kind, law, its draws' positions, absence."""

    kind: str               # constant | random | side
    law: str = ""
    draws: tuple = ()       # positions in TSpec.draws of its uniforms (1, or 2 for gaussian); band: in TSpec.band
    absent: bool = False    # μ/μ' identically zero: compiled out of the flux


@dataclass(frozen=True)
class TSpec(SpecBase):
    precision: str
    width: int
    periodic: bool
    scheme: str             # SWEEP | REG | ROWS
    strip: int              # columns per thread (ROWS); the width (SWEEP, REG)
    random_p: bool
    draws: tuple            # STREAM_COEF draw indices read per grain, sorted
    coefs: tuple            # CoefShape of eta, eta_prime, mu, mu_prime
    overload: str
    pile: bool
    profile: bool
    hist: bool
    response: bool
    outflow: bool
    fields: bool
    corr: bool
    pressure: bool
    rng: str = "philox4x32-10"   # run.rng: the Philox round count
    blocked: bool = False        # corr_columns > 1 (else no integer division per grain)
    coalesced: bool = True       # GPU state layouts (see tensorial_site.layout); False: realisation-major (CPU)
    no_tension: str = ""         # plan.no_tension: "" (no rule compiled), "open_legs", "arch" (.tension)
    band: tuple = ()             # (STREAM_COEF draw index, modes M) of each band noise, by draw (.band)
    antithetic: bool = False     # plan.antithetic: band phases of realisation r from pair r // 2 (.band)

    ROW_SLOTS = (("profile", ("S1", "S2", "X1", "X2")), ("response", ("CX",)),
                 ("outflow", ("LL", "LR", "XL", "XR")))
    HIST_SLOTS = ("HS1", "HS2", "VS1", "VS2")


def ordered(plan: TPlan) -> list:
    """The plan's coefficients in the kernels' order η, η', μ, μ' (a preset may list them otherwise)."""
    c = plan.coef
    return [c[name] for name in COEFFICIENTS]


def make_spec(plan: TPlan, scheme: str, strip: int, coalesced: bool = True) -> TSpec:
    draws, band = plan.column_draws(), plan.band_noises()
    bpos = [d for d, _ in band]
    shapes = tuple(CoefShape(c.kind, c.law, tuple((bpos if c.law == "band" else draws).index(d) for d in c.draws),
                             c.is_zero and c.name in ("mu", "mu_prime")) for c in ordered(plan))
    return TSpec(
        precision=plan.precision, width=plan.width, periodic=plan.periodic, scheme=scheme,
        strip=plan.width if scheme != ROWS else strip, random_p=plan.random_p, draws=draws, coefs=shapes,
        overload=plan.overload.kind, pile=bool(plan.pile_c), profile=plan.profile, hist=bool(plan.hist_depths),
        response=plan.response, outflow=plan.outflow and not plan.periodic and plan.height > 1,
        fields=plan.fields, corr=bool(plan.corr_depths), pressure=bool(plan.pressure_depths),
        rng=getattr(plan, "rng", "philox4x32-10"), blocked=plan.corr_columns > 1, coalesced=coalesced,
        no_tension=plan.no_tension, band=band, antithetic=plan.antithetic)


def generator(spec: TSpec):
    """The Philox ``wp.func`` of ``spec.rng`` (integer-only: the same for both precisions)."""
    names = getattr(philox, "GENERATORS", {"philox4x32-10": "philox4x32_10"})
    return getattr(TF["float64"], names[spec.rng])


def _params_struct(real):
    V4 = wp.types.vector(length=4, dtype=real)
    V8I = wp.types.vector(length=8, dtype=wp.int32)

    @wp.struct
    class TParams:
        seed: wp.uint32
        wg: real            # grain weight (body force of every child of the loaded channel)
        ov_add: real        # uniform: B0; random: mean; point: magnitude
        ov_amp: real        # random: A0·√3
        ov_col: int
        r: real             # τ/a = 1/tan ψ
        tan2: real          # tan²ψ (three-leg with random p)
        p_max: real         # p_M (three-leg with random p)
        spread_t: real      # d_t
        spread_x: real      # d_x
        cmean: V4           # eta, eta_prime, mu, mu_prime: mean (constant: value; side: value)
        cscale: V4
        csigma: V4
        czmax: V4
        ccentre: wp.vec4i   # side texture centre column
        draws: V8I          # the STREAM_COEF draw index of each position of TSpec.draws (band noises: TSpec.band)
        corr_rows: int      # ℓ_t
        corr_cols: int      # ℓ_x
        pile_c: wp.float64
        pile_cap: int
        pile_center: wp.float64
        bpu: wp.float64     # σzz histogram bins per unit of u
        bins: int
        umax: wp.float64    # σxz histogram: [-u_max, u_max)
        bpu_x: wp.float64   # its bins per unit of v: bins/(2 u_max)
        source: int
        periodic: int
    return TParams


PARAMS = {p: _params_struct(REAL[p]) for p in REAL}


def make_params(plan: TPlan):
    """The run-time numbers of ``plan``, rounded to the state precision as NumPy does (``real(x)``)."""
    p = PARAMS[plan.precision]()
    ov = plan.overload
    p.seed = plan.seed
    p.wg = plan.grain_weight
    p.ov_add, p.ov_amp, p.ov_col = ov.added, ov.amplitude, ov.point_column
    p.r = plan.r
    p.tan2 = plan.tan2
    p.p_max = plan.p_value
    p.spread_t = plan.spread_t
    p.spread_x = plan.spread_x
    V4 = wp.types.vector(length=4, dtype=REAL[plan.precision])
    p.cmean = V4(*[c.mean for c in ordered(plan)])
    p.cscale = V4(*[c.scale for c in ordered(plan)])
    p.csigma = V4(*[c.sigma for c in ordered(plan)])
    p.czmax = V4(*[c.zmax for c in ordered(plan)])
    p.ccentre = wp.vec4i(*[c.centre for c in ordered(plan)])
    draws = list(plan.column_draws())
    p.draws = wp.types.vector(length=8, dtype=wp.int32)(*(draws + [0] * (8 - len(draws))))
    p.corr_rows = plan.corr_rows
    p.corr_cols = plan.corr_columns
    p.pile_c = plan.pile_c
    p.pile_cap = plan.pile_cap
    p.pile_center = plan.pile_center
    nb = plan.hist_bins
    p.bpu = nb / plan.hist_umax if nb else 0.0
    p.bins = nb
    p.umax = plan.hist_umax
    p.bpu_x = nb / (2.0 * plan.hist_umax) if nb else 0.0
    p.source = plan.response_source
    p.periodic = 1 if plan.periodic else 0
    return p


__all__ = ["TSpec", "CoefShape", "make_spec", "generator", "make_params", "PARAMS", "TF", "SWEEP", "ROWS",
           "REG", "STREAM_COEF", "STREAM_P"]
