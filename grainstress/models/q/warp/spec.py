"""What the Warp kernels are specialised on, and the numbers they read at run time.

:class:`Spec` holds only what changes the generated code (precision, width,
legs, boundary, the *shape* of the q family, the overload kind, which
observers exist, the scheme); it is the cache key of the kernel factories.
Numbers that do not change the code (seed, grain weight, overload values,
family parameters, histogram bins, source column) travel in a
:class:`Params` struct, so that scenes differing only in them share one
compiled module.

Slots of the per-site accumulator vector (float64, :mod:`.specs`), in order: profile
``S1, S2`` (shifted sums of w - <w>_d), centroid ``CX``, outflow ``LL, LR``
(these are the *row* slots, stored per row), then histogram ``HS1, HS2``
(shifted sums of u - 1, stored per histogram depth).
"""

from dataclasses import dataclass

import warp as wp

from grainstress.models.q.plan import QFamily, QPlan
from grainstress.models.qfamily.plan import family_shape  # noqa: F401 (the spec's cache key)
from grainstress.backends.warp.specs import SpecBase

SWEEP = "sweep"   # one thread per realisation, all rows in one launch
ROWS = "rows"     # one thread per (realisation, strip of columns), one launch per row
REG = "reg"       # SWEEP with the row in registers (narrow silos, models/q/warp/register.py)
TILE = "tile"     # ROWS with T rows per launch from a window in registers (models/q/warp/tile.py)


def _leaf(f: QFamily) -> QFamily:
    return f.base if f.name == "arching" else f


@dataclass(frozen=True)
class Spec(SpecBase):
    precision: str
    width: int
    legs: int
    periodic: bool
    family: QFamily          # numbers zeroed (see family_shape)
    overload: str            # none | uniform | random | point
    profile: bool
    hist: bool
    response: bool
    outflow: bool
    fields: bool
    corr: bool
    scheme: str              # SWEEP | REG | ROWS | TILE
    strip: int               # columns per thread (ROWS); the width (SWEEP)
    # TILE: at most this many rows per launch (0: tile.ROWS_PER_LAUNCH); the bits do not depend on it
    tile_rows: int = 0
    # section 2.5 effects (models/q/warp/features.py); the defaults compile none of them
    reflect: bool = False    # reflecting walls (open sides otherwise)
    pile: tuple = ()         # sandpile (c, cap, x_c): grains only inside |x| <= c·(t + cap)
    bias: tuple = ()         # Edwards' bias (V0, noise, x_c), N = 2
    pressure: bool = False   # w(x) at the pressure depths (the ``press`` kernel)
    rng: str = "philox4x32-10"   # run.rng (formulae/philox.py GENERATORS)
    # REG, even N, periodic: one row function for both row parities, the child of each parent picked
    # at run time from t % 2 (half the unrolled code, two selects per site; models/q/warp/register.py)
    one_body: bool = False

    ROW_SLOTS = (("profile", ("S1", "S2")), ("response", ("CX",)), ("outflow", ("LL", "LR")))
    HIST_SLOTS = ("HS1", "HS2")

    @property
    def draws(self) -> int:
        if self.bias:   # the family is fixed; the bias noise is draw 0
            return 1 if self.bias[1] > 0.0 else 0
        return self.family.draws

    @property
    def nblk(self) -> int:
        return -(-self.width // self.K)

    @property
    def strips(self) -> bool:
        """The state uses the strip-major layout and one thread per (realisation, strip): ROWS, TILE."""
        return self.scheme in (ROWS, TILE)


def make_spec(plan: QPlan, scheme: str, strip: int, one_body: bool = False, tile_rows: int = 0) -> Spec:
    return Spec(
        precision=plan.precision, width=plan.width, legs=plan.legs, periodic=plan.periodic,
        family=family_shape(plan.family), overload=plan.overload.kind,
        profile=plan.profile, hist=bool(plan.hist_depths), response=plan.response,
        outflow=plan.outflow and not plan.periodic and plan.height > 1, fields=plan.fields,
        corr=bool(plan.corr_depths), scheme=scheme,
        strip=strip if scheme in (ROWS, TILE) else plan.width, tile_rows=tile_rows if scheme == TILE else 0,
        reflect=plan.boundary == "reflecting",
        pile=(plan.pile_c, plan.pile_cap, plan.pile_center) if plan.pile_c else (),
        bias=(plan.bias_v0, plan.bias_noise, plan.pile_center) if plan.bias_v0 else (),
        pressure=bool(plan.pressure_depths), rng=plan.rng,
        one_body=one_body and scheme == REG and plan.periodic and plan.legs % 2 == 0)


def _params_struct(real):
    @wp.struct
    class Params:
        seed: wp.uint32
        wg: real          # grain weight (the body force added to every child)
        ov_add: real      # uniform: B0; random: mean; point: magnitude
        ov_amp: real      # random: A0·√3
        ov_col: int       # point: column
        qfix: real        # 1/N (fixed family)
        lam: real         # bounded λ (of the family or of arching's base)
        base: real        # bounded (1-λ)/N
        inv_gamma: real   # power 1/γ
        p_arch: real      # arching probability
        bpu: wp.float64   # histogram bins per unit of u
        bins: int
        source: int       # response source column
        periodic: int
    return Params


PARAMS = {"float32": _params_struct(wp.float32), "float64": _params_struct(wp.float64)}


def make_params(plan: QPlan):
    """The run-time numbers of ``plan``, rounded to the state precision as NumPy does (``real(x)``)."""
    p = PARAMS[plan.precision]()
    ov = plan.overload
    p.seed = plan.seed
    p.wg = plan.grain_weight
    p.ov_add, p.ov_amp, p.ov_col = ov.added, ov.amplitude, ov.point_column
    p.qfix = 1.0 / plan.legs
    leaf = _leaf(plan.family)
    p.lam = leaf.lam if leaf.name == "bounded" else 1.0
    p.base = leaf.base_fraction if leaf.name == "bounded" else 0.0
    p.inv_gamma = leaf.inv_gamma
    p.p_arch = plan.family.p_arch
    p.bpu = plan.hist_bins / plan.hist_umax if plan.hist_bins else 0.0
    p.bins = plan.hist_bins
    p.source = plan.response_source
    p.periodic = 1 if plan.periodic else 0
    return p
