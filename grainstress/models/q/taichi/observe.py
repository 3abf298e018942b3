"""Observers of one tile of row t of one realisation: partial results, no float atomics.

What each writes (definitions as in :mod:`grainstress.backends.numpy.observe`):

* ``PR[b, tt, tile, C_PROF..+1]``: mean and M2 of w over the tile (two-pass);
* ``PR[b, tt, tile, C_CX]``: Σ_i g_i·x_i over the tile (centroid, x from ``centred_x``);
* ``PH[b, jh, tile, 0..1]``: mean and M2 of u = w/<w>_d over the tile, and the
  histogram counts of u in ``HC[granule, jh, bin + 1]`` (integer atomics: exact
  in any order; bin 0 is the underflow, bins + 1 the overflow);
* ``PC[b, jc, tile, x]``: Σ_i δw_i·δw_{i+x} over the tile's i (circular lags for
  periodic sides, i < W - x for open ones), and ``PC[.., L+1]`` = Σ_i δw_i;
* ``RS[b, jr, i]``: g at the response depths, then w at the pressure depths
  (``RS[b, NRD + jp, i]``, the pressure profile); ``FW[b, ch, t, i]``: full fields.

``tt`` is the row's index within the current chunk of rows; ``DX[t]`` gives
the histogram, correlation and response slots of row t (-1: none), so that
no work is done at depths not requested.  Everything is float64, as in the
reference.  :mod:`.reduce` merges the partials in a fixed order.
"""

import types

import taichi as ti

from grainstress.models.q.plan import QPlan
from grainstress.observables.moments import GRANULE
from grainstress.backends.taichi.prims import observers
from grainstress.backends.taichi.buffers import nominal_field
from grainstress.backends.contract import MAX_FIELDS
from grainstress.backends.taichi.layout import TILE
from grainstress.models.q.taichi.spec import Spec


def make_observe(plan: QPlan, sp: Spec, ix):
    """``ti.func observe_tile(S, PR, PH, PC, RS, FW, HC, DX, b, r, t, tt, tl)``: the observers of tile tl of
    row t of realisation b (see the module doc)."""
    cfg = _observe_constants(plan, sp)
    nominal_mean, tile_moments_w, dw = _tile_sums(cfg, ix)
    return _observe_tile(cfg, ix, nominal_mean, tile_moments_w, dw)


def _observe_constants(plan: QPlan, sp: Spec) -> types.SimpleNamespace:
    """The observers' compile-time constants (which observables, their channels, bins and lags) and the
    field of nominal means."""
    O = observers()
    W, N, CH = sp.W, sp.N, sp.CH
    profile, response, fields = plan.profile, plan.response, plan.fields
    hist, corr, resp_rows = bool(sp.hist_slots), bool(sp.corr_slots), bool(sp.resp_slots)
    pres, NRD = bool(sp.pres_slots), len(sp.resp_slots)
    C_PROF, C_CX = sp.C_PROF, sp.C_CX
    bpu = plan.hist_bins / plan.hist_umax if hist else 0.0
    bins = plan.hist_bins
    L = plan.corr_max_lag
    periodic = plan.periodic
    iper = 1 if periodic else 0
    src = plan.response_source

    nominal = nominal_field(plan)
    return types.SimpleNamespace(
        O=O, W=W, N=N, CH=CH, profile=profile, response=response, fields=fields, hist=hist, corr=corr,
        resp_rows=resp_rows, pres=pres, NRD=NRD, C_PROF=C_PROF, C_CX=C_CX, bpu=bpu, bins=bins, L=L,
        periodic=periodic, iper=iper, src=src, nominal=nominal)


def _tile_sums(cfg, ix):
    """(``nominal_mean``, ``tile_moments_w``, ``dw``): <w> at a depth, two-pass moments of w or u over a
    tile, and δw of one site."""
    nominal = cfg.nominal

    @ti.func
    def nominal_mean(t):
        """<w> at depth t + 1: ``QPlan.nominal_means`` (exact also under a sandpile)."""
        return nominal[t]

    @ti.func
    def tile_moments_w(S: ti.template(), b, par, c0, c1, scale: ti.template(), nm):
        """Two-pass mean and M2 of w (scale = 0) or of u = w/nm (scale = 1) over [c0, c1)."""
        s = ti.f64(0.0)
        for i in range(c0, c1):
            x = ti.f64(S[ix.s(b, 0, par, i)])
            if ti.static(scale):
                x = x / nm
            s += x
        m = s / ti.f64(c1 - c0)
        m2 = ti.f64(0.0)
        for i in range(c0, c1):
            x = ti.f64(S[ix.s(b, 0, par, i)])
            if ti.static(scale):
                x = x / nm
            d = x - m
            m2 += d * d
        return m, m2

    @ti.func
    def dw(S: ti.template(), b, par, i, nm):
        return ti.f64(S[ix.s(b, 0, par, i)]) - nm

    return nominal_mean, tile_moments_w, dw


def _observe_tile(cfg, ix, nominal_mean, tile_moments_w, dw):
    """``observe_tile``: every observer of one tile of one row of one realisation."""
    O, W, N, CH, profile, response, fields = cfg.O, cfg.W, cfg.N, cfg.CH, cfg.profile, cfg.response, cfg.fields
    hist, corr, resp_rows = cfg.hist, cfg.corr, cfg.resp_rows
    pres, NRD, C_PROF, C_CX = cfg.pres, cfg.NRD, cfg.C_PROF, cfg.C_CX
    bpu, bins, L, periodic, iper, src = cfg.bpu, cfg.bins, cfg.L, cfg.periodic, cfg.iper, cfg.src

    @ti.func
    def observe_tile(S: ti.template(), PR: ti.template(), PH: ti.template(), PC: ti.template(),
             RS: ti.template(), FW: ti.template(), HC: ti.template(), DX: ti.template(),
             b, r, t, tt, tl):
        par = t % 2
        c0 = tl * TILE
        c1 = ti.min(c0 + TILE, W)
        nm = nominal_mean(t)
        if ti.static(profile):
            m, m2 = tile_moments_w(S, b, par, c0, c1, 0, nm)
            PR[ix.ix4(b, tt, tl, C_PROF)] = m
            PR[ix.ix4(b, tt, tl, C_PROF + 1)] = m2
        if ti.static(response):
            shift = O.row_shift(N, t)
            cx = ti.f64(0.0)
            for i in range(c0, c1):
                cx += ti.f64(S[ix.s(b, 1, par, i)]) * O.centred_x(i, shift, src, W, iper)
            PR[ix.ix4(b, tt, tl, C_CX)] = cx
        if ti.static(hist):
            jh = DX[t, 0]
            if jh >= 0:
                m, m2 = tile_moments_w(S, b, par, c0, c1, 1, nm)
                PH[ix.ix4(b, jh, tl, 0)] = m
                PH[ix.ix4(b, jh, tl, 1)] = m2
                g = b // GRANULE
                for i in range(c0, c1):
                    u = ti.f64(S[ix.s(b, 0, par, i)]) / nm
                    HC[g, jh, O.hist_bin(u, bpu, bins) + 1] += 1
        if ti.static(corr):
            jc = DX[t, 1]
            if jc >= 0:
                sd = ti.f64(0.0)
                for i in range(c0, c1):
                    sd += dw(S, b, par, i, nm)
                PC[ix.ix4(b, jc, tl, L + 1)] = sd
                for x in range(L + 1):
                    a = ti.f64(0.0)
                    if ti.static(periodic):
                        for i in range(c0, c1):
                            j = i + x
                            if j >= W:
                                j -= W
                            a += dw(S, b, par, i, nm) * dw(S, b, par, j, nm)
                    else:
                        for i in range(c0, ti.min(c1, W - x)):
                            a += dw(S, b, par, i, nm) * dw(S, b, par, i + x, nm)
                    PC[ix.ix4(b, jc, tl, x)] = a
        if ti.static(resp_rows):
            jr = DX[t, 2]
            if jr >= 0:
                for i in range(c0, c1):
                    RS[ix.ix3(b, jr, i)] = ti.f64(S[ix.s(b, 1, par, i)])
        if ti.static(pres):
            jp = DX[t, 3]
            if jp >= 0:
                for i in range(c0, c1):
                    RS[ix.ix3(b, NRD + jp, i)] = ti.f64(S[ix.s(b, 0, par, i)])
        if ti.static(fields):
            if r < MAX_FIELDS:
                for i in range(c0, c1):
                    for ch in ti.static(range(CH)):
                        FW[b, ch, t, i] = ti.f64(S[ix.s(b, ch, par, i)])

    return observe_tile
