"""What the 2+1-D Warp kernels are specialised on, and the numbers they read at run time.

:class:`Spec` holds what changes the generated code: precision, width, lattice, legs, sides, the
*shape* of the q family, the overload kind, the observers, the generator, and the thread geometry
(``strip`` columns × ``segment`` lines of a layer per thread, :mod:`.row`).  Numbers that do not
change the code (seed, grain weight, overload values, family parameters, histogram bins, source)
travel in a :class:`Params` struct.

Slots of the per-thread float64 accumulator (in this order, each only when observed): profile
``S1, S2`` (shifted sums of w - <w>_d), centroid ``CX, CY`` (Σ g·x, Σ g·y), stored per row; then the
histogram's ``HS1, HS2`` (shifted sums of u - 1), stored per histogram depth.
"""

from dataclasses import dataclass

import warp as wp

from grainstress.formulae.lattice3d import LATTICE_CODES
from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.models.q3d.plan import Q3Plan
from grainstress.models.qfamily.plan import QFamily, family_shape

# Philox blocks per strip, per precision: 8 columns a thread in float32, 2 in float64.  Narrow strips
# keep the unrolled ring of S + 1 parents small enough for full occupancy; their halo calls (one more
# per draw and line) cost less than the registers wide strips take (benchmarks/q3d_probe.py,
# benchmarks/RESULTS.md section 0).  The strip changes no result: the keying is per parent.
STRIP_CALLS = {"float32": 2, "float64": 1}
SEGMENT = 16         # lines of a layer per thread


@dataclass(frozen=True)
class Spec:
    precision: str
    width: int
    lattice: str
    legs: int
    periodic: bool
    family: QFamily          # numbers zeroed (family_shape)
    overload: str            # none | uniform | random
    profile: bool
    hist: bool
    response: bool
    corr: bool               # the correlation lag kernel (grainstress.backends.warp.layers.lag_kernel)
    rng: str
    strip: int               # columns per thread: a multiple of K dividing the width
    segment: int             # lines per thread (the last segment of a layer may be shorter)
    prefetch: bool = False   # row kernels load line l + 1 while they split line l (site.line_loader)

    @property
    def K(self) -> int:
        return COLUMNS_PER_CALL[self.precision]

    @property
    def code(self) -> int:
        return LATTICE_CODES[self.lattice]

    @property
    def draws(self) -> int:
        return self.family.draws

    @property
    def nstrips(self) -> int:
        return self.width // self.strip

    @property
    def nsegments(self) -> int:
        return -(-self.width // self.segment)

    @property
    def threads(self) -> int:
        """Threads per realisation of a row launch: strips × segments (their partial sums per row)."""
        return self.nstrips * self.nsegments

    @property
    def slots(self) -> dict[str, int]:
        names = (["S1", "S2"] if self.profile else []) + (["CX", "CY"] if self.response else [])
        n_row = len(names)
        names += ["HS1", "HS2"] if self.hist else []
        out = {n: i for i, n in enumerate(names)}
        out.update(n_row=n_row, n=max(1, len(names)))
        return out


def strip_for(width: int, precision: str, calls: int | None = None) -> int:
    """Columns per thread: the largest multiple of K dividing ``width``, at most ``calls`` Philox blocks
    (default ``STRIP_CALLS[precision]``)."""
    K = COLUMNS_PER_CALL[precision]
    calls = STRIP_CALLS[precision] if calls is None else calls
    best = K
    for m in range(1, calls + 1):
        if width % (m * K) == 0:
            best = m * K
    return best


def prefetch_pays(plan: Q3Plan) -> bool:
    """Whether the row kernels should prefetch the next line's parents (``Spec.prefetch``, the same bits):
    in float32 for the families that draw little per grain (fixed, binary, the spacings sampler), whose
    rows wait on the loads; measured on an H200 (64 x 1024² x 256, RESULTS §0, eleventh session): fixed
    121 -> 177, binary 103 -> 155, spacings 109 -> 128 G/s, while the exponential sampler lost (70 -> 61)
    and float64 gained nothing."""
    f = plan.family
    return plan.precision.single and (f.name in ("fixed", "binary") or f.spacings)


def make_spec(plan: Q3Plan, strip_calls: int | None = None, segment: int = SEGMENT,
              prefetch: bool | None = False) -> Spec:
    """The spec of ``plan``; ``prefetch`` None: :func:`prefetch_pays`."""
    if prefetch is None:
        prefetch = prefetch_pays(plan)
    return Spec(precision=str(plan.precision), width=plan.width, lattice=plan.lattice, legs=plan.legs,
                periodic=plan.periodic, family=family_shape(plan.family), overload=plan.overload.kind,
                profile=plan.profile, hist=bool(plan.hist_depths), response=plan.response,
                corr=bool(plan.corr_depths), rng=plan.rng,
                strip=strip_for(plan.width, plan.precision, strip_calls), segment=min(segment, plan.width),
                prefetch=prefetch)


def _params_struct(real):
    @wp.struct
    class Params:
        seed: wp.uint32
        wg: real          # grain weight (the body force added to every child)
        ov_add: real      # uniform: B0; random: mean
        ov_amp: real      # random: A0·√3
        qfix: real        # 1/N (fixed family)
        lam: real         # bounded λ (of the family or of arching's base)
        base: real        # bounded (1-λ)/N
        inv_gamma: real   # power 1/γ
        p_arch: real      # arching probability
        bpu: wp.float64   # histogram bins per unit of u
        bins: int
        source: int       # response source (x, y)
        source_y: int
        periodic: int
    return Params


PARAMS = {"float32": _params_struct(wp.float32), "float64": _params_struct(wp.float64)}


def make_params(plan: Q3Plan):
    """The run-time numbers of ``plan`` (rounded to the state precision on assignment, as NumPy's ``real(x)``)."""
    p = PARAMS[str(plan.precision)]()
    ov = plan.overload
    leaf = plan.family.base if plan.family.name == "arching" else plan.family
    p.seed = plan.seed
    p.wg = plan.grain_weight
    p.ov_add = ov.added
    p.ov_amp = ov.amplitude
    p.qfix = 1.0 / plan.legs
    p.lam = leaf.lam if leaf.name == "bounded" else 1.0
    p.base = leaf.base_fraction if leaf.name == "bounded" else 0.0
    p.inv_gamma = leaf.inv_gamma
    p.p_arch = plan.family.p_arch
    p.bpu = plan.hist_bins / plan.hist_umax if plan.hist_bins else 0.0
    p.bins = plan.hist_bins
    p.source = plan.response_source
    p.source_y = plan.response_source_y
    p.periodic = 1 if plan.periodic else 0
    return p
