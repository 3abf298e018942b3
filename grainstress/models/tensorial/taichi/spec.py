"""Compile-time layout of the Taichi tensorial kernels, derived once from a :class:`TPlan`.

Everything here is a plain Python value read through ``ti.static``: an
absent effect (no response, no noise, no outflow ...) compiles to nothing
and gets no buffer.

Per-realisation buffers (b first, stored flat where the inner loops touch them):

* state ``S`` (b, ch, parity, i): channels ``F_t``, ``F_x`` and, with a
  response, ``g_t``, ``g_x`` (CH = 2 or 4), rows double-buffered by parity;
* coefficient rows ``CB`` (b, k, i): the per-grain coefficients of the
  current noise block of rows, one row per *varying* coefficient
  (``varying``: d_t and η of the three-leg model with random p, and every
  ``random`` de Gennes coefficient); constants and side textures are
  computed inline and have no row; after them, one row per band noise
  (``band``, law ``band``) holding its M phases u_n in columns 0..M-1
  (M < W), drawn once per block of rows (``NCB`` rows in all);
* ``PR`` (b, row of chunk, NPR): per-row partials, float64:
  site moments (mean, M2 over the row) of F_t and F_x at ``C_PROF``/``C_PSH``,
  then NW per-realisation values at ``C_W`` (centroid, centroid², peak
  masses, positions, variances, separation, outflows), see ``welford``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import taichi as ti

from grainstress.formulae import observe, philox, pile, uniform
from grainstress.models.tensorial.formulae import noise
from grainstress.models.tensorial.formulae import observe as observe_tensorial
from grainstress.models.tensorial.formulae import emission as tensorial
from grainstress.formulae.bind import bind_modules
from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.models.tensorial.plan import TPlan
from grainstress.backends.taichi.prims import namespace
from grainstress.backends.taichi.layout import channels, depth_slots, mean_overload


def tensor_namespace(precision: str) -> dict:
    """The q-model's Taichi names plus those the noise laws and the pile need (``sqrt``, ``cos``, ``tan``,
    ``maximum``, ``absolute``)."""
    ns = namespace(precision)
    ns.update({"sqrt": ti.sqrt, "cos": ti.cos, "tan": ti.tan, "maximum": ti.max, "absolute": ti.abs})
    return ns


@lru_cache(maxsize=None)
def tphysics(precision: str):
    """philox, uniform, tensorial, noise and pile formulae as ``ti.func`` in ``precision``."""
    return bind_modules([philox, uniform, tensorial, noise, pile], tensor_namespace(precision), wrap=ti.func)


@lru_cache(maxsize=None)
def tgeometry():
    """The pile geometry (formulae.pile), evaluated in float64 on every precision as the references do."""
    return bind_modules([pile], tensor_namespace("float64"), wrap=ti.func)


@lru_cache(maxsize=None)
def tobservers():
    """observe and observe_tensorial formulae as ``ti.func`` in float64 (as the reference)."""
    return bind_modules([observe, observe_tensorial], tensor_namespace("float64"), wrap=ti.func)


# the per-realisation values merged by Welford updates (PR channels C_W + index), in AD order
WELFORD_RESPONSE = ("centroid", "centroid2", "mass_m", "mass_p", "x_m", "x_p", "var_m", "var_p", "sep")
WELFORD_OUTFLOW = ("out_t_left", "out_t_right", "out_x_left", "out_x_right")


@dataclass(frozen=True)
class TSpec:
    W: int
    H: int
    K: int                  # columns per Philox call (4 float32, 2 float64)
    CH: int                 # state channels: 2 (F_t, F_x) or 4 (+ g_t, g_x)
    varying: tuple          # names of the coefficient rows of CB, in order
    noise_draws: tuple      # distinct STREAM_COEF draw indices read per noise column (sorted; band noises: ``band``)
    NBN: int                # noise columns per row: ceil(W / corr_columns)
    NKB: int                # Philox blocks per noise row: ceil(NBN / K)
    NBLK: int               # Philox blocks per grain row: ceil(W / K)
    C_PROF: int             # F_t mean, M2 (or -1)
    C_PSH: int              # F_x mean, M2 (or -1)
    C_W: int                # first Welford channel
    welford: tuple          # names of the Welford channels
    NPR: int
    hist_slots: tuple
    corr_slots: tuple
    resp_slots: tuple
    pres_slots: tuple
    mean_overload: float
    band: tuple = ()        # (STREAM_COEF draw index, modes M) of each band noise, by draw (phases: CB row NV + j)
    antithetic: bool = False    # plan.antithetic: band phases of realisation r from pair r // 2, shifted by (r % 2)/2

    @property
    def NCB(self) -> int:
        """Rows of CB: the varying coefficients, then the phases of each band noise."""
        return len(self.varying) + len(self.band)

    @property
    def band_calls(self) -> tuple:
        """The Philox calls of each band noise's phases per realisation and block of rows: ceil(M/K)."""
        return tuple(-(-modes // self.K) for _, modes in self.band)

    def w(self, name: str) -> int:
        """PR channel of Welford value ``name``."""
        return self.C_W + self.welford.index(name)

    @property
    def NAD(self) -> int:
        """AD channels: the site-moment pairs in place, then (mean, M2) of each Welford value."""
        return self.C_W + 2 * len(self.welford)


def tspec_of(plan: TPlan) -> TSpec:
    W = plan.width
    K = COLUMNS_PER_CALL[plan.precision]
    varying = (("dt", "eta") if plan.random_p else ()) + tuple(c.name for c in plan.coefs if c.kind == "random")
    # the draws read per noise column (every random law but band); the band noises' draws and modes apart
    draws, band = plan.column_draws(), plan.band_noises()
    nbn = -(-W // plan.corr_columns)
    c_prof, c_psh, c = channels((plan.profile, 2), (plan.profile, 2))
    welford = (WELFORD_RESPONSE if plan.response else ()) + (WELFORD_OUTFLOW if plan.outflow else ())
    return TSpec(W=W, H=plan.height, K=K, CH=4 if plan.response else 2, varying=varying, noise_draws=draws,
                 NBN=nbn, NKB=-(-nbn // K), NBLK=-(-W // K), C_PROF=c_prof, C_PSH=c_psh, C_W=c,
                 welford=welford, NPR=c + len(welford), mean_overload=mean_overload(plan), band=band,
                 antithetic=plan.antithetic, **depth_slots(plan))
