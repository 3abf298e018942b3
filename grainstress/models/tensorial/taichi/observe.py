"""Observers of one row of one realisation (tensorial models), and their per-granule merges.

Definitions as in :mod:`grainstress.models.tensorial.numpy_observe` (σzz = F_t, σxz = F_x,
response (g_t, g_x)); everything float64.  A thread owns a whole row, so it
writes partial results with no atomics at all:

* ``PR[b, tt, ·]`` (per row of the chunk): site moments (two-pass mean, M2
  over the W sites) of F_t and F_x; centroid Σ g_t·x and its square; the
  response peaks of the halves h = -, +: m_h = Σ w_h g_t, X_h, V_h
  (:func:`observe_tensorial.half_weight`), and X_+ - X_-; the outflows;
* ``PH[b, jh, 0..3]``: site moments of u = F_t/<σzz>_d and v = F_x/<σzz>_d,
  ``PHC[b, jh, 0|1, bin + 1]`` the counts of u (``hist_bin``) and v (``sxz_bin``);
* ``PC[b, jc, x]``: a(x) = mean_i δF_t,i·δF_t,i+x, and mean_i δF_t at x = L + 1;
* ``RS[b, jr, 0|1, i]``: g_t, g_x at the response depths; ``PP[b, jp, i]``: F_t at
  the pressure depths; ``FW[b, ch, t, i]``: full fields of F_t (and g_t).

:func:`make_treduce` merges them per granule (GRANULE realisations) in
increasing realisation order with Chan's update (:func:`.reduce.chan`), so
the result does not depend on the batch size or thread count.
"""

import types

import taichi as ti

from grainstress.models.tensorial.plan import TPlan
from grainstress.observables.moments import GRANULE
from grainstress.backends.contract import MAX_FIELDS
from grainstress.backends.taichi.buffers import nominal_field
from grainstress.backends.taichi.reduce import chan, granule_range, over_realisations
from grainstress.models.tensorial.taichi.physics import FT, FX, GT, GX
from grainstress.models.tensorial.taichi.spec import TSpec, tobservers

nd = ti.types.ndarray


def make_tobserve(plan: TPlan, sp: TSpec, s):
    """``ti.func observe_row(S, PR, PH, PHC, PC, RS, PP, FW, DX, b, r, t, tt)``; ``s`` is the state index."""
    cfg = _observe_constants(plan, sp)
    site_moments, xc = _row_sums(cfg, s)
    peaks = _peaks(cfg, s, xc)
    return _observe_row(cfg, s, site_moments, xc, peaks)


def _observe_constants(plan: TPlan, sp: TSpec) -> types.SimpleNamespace:
    """The observers' compile-time constants: which observables, their channels, bins and lags."""
    O = tobservers()
    W = sp.W
    WF = float(W)
    nominal = nominal_field(plan)
    profile, response, fields = plan.profile, plan.response, plan.fields
    hist, corr = bool(sp.hist_slots), bool(sp.corr_slots)
    resp_rows, pres = bool(sp.resp_slots), bool(sp.pres_slots)
    C_PROF, C_PSH = sp.C_PROF, sp.C_PSH
    cw = {n: sp.w(n) for n in sp.welford}
    ch_mass, ch_x, ch_var = (cw.get(n, -1) for n in ("mass_m", "x_m", "var_m"))
    ch_cen, ch_cen2, ch_sep, ch_xp = (cw.get(n, -1) for n in ("centroid", "centroid2", "sep", "x_p"))
    bins = plan.hist_bins
    bpu = bins / plan.hist_umax if hist else 0.0
    sbpu = bins / (2.0 * plan.hist_umax) if hist else 0.0
    umax = plan.hist_umax
    L = plan.corr_max_lag
    periodic = plan.periodic
    iper = 1 if periodic else 0
    src = plan.response_source
    CHF = 2 if response else 1
    return types.SimpleNamespace(
        O=O, W=W, WF=WF, nominal=nominal, profile=profile, response=response, fields=fields, hist=hist,
        corr=corr, resp_rows=resp_rows, pres=pres, C_PROF=C_PROF, C_PSH=C_PSH, ch_mass=ch_mass, ch_x=ch_x,
        ch_var=ch_var, ch_cen=ch_cen, ch_cen2=ch_cen2, ch_sep=ch_sep, ch_xp=ch_xp, bins=bins, bpu=bpu,
        sbpu=sbpu, umax=umax, L=L, periodic=periodic, iper=iper, src=src, CHF=CHF)


def _row_sums(cfg, s):
    """(``site_moments``, ``xc``): two-pass moments over a row, and the centred position of a column."""
    O, W, WF, src, iper = cfg.O, cfg.W, cfg.WF, cfg.src, cfg.iper

    @ti.func
    def site_moments(S: ti.template(), b, ch: ti.template(), par, nm):
        """Two-pass mean and M2 over the row of x = value / nm."""
        sm = ti.f64(0.0)
        for i in range(W):
            sm += ti.f64(S[s(b, ch, par, i)]) / nm
        m = sm / WF
        m2 = ti.f64(0.0)
        for i in range(W):
            d = ti.f64(S[s(b, ch, par, i)]) / nm - m
            m2 += d * d
        return m, m2

    @ti.func
    def xc(i):
        return O.centred_x(i, ti.f64(0.0), src, W, iper)

    return site_moments, xc


def _peaks(cfg, s, xc):
    """``peaks``: the response peaks (m_h, X_h, V_h) of the halves h = -, + and their separation."""
    O, W, ch_mass = cfg.O, cfg.W, cfg.ch_mass
    ch_x, ch_var, ch_sep, ch_xp = cfg.ch_x, cfg.ch_var, cfg.ch_sep, cfg.ch_xp

    @ti.func
    def peaks(S: ti.template(), PR: ti.template(), b, par, tt):
        for h in ti.static(range(2)):
            side = 2 * h - 1
            m = ti.f64(0.0)
            sx = ti.f64(0.0)
            for i in range(W):
                x = xc(i)
                wg = ti.f64(S[s(b, GT, par, i)]) * O.half_weight(x, side)
                m += wg
                sx += wg * x
            X = sx / m
            sv = ti.f64(0.0)
            for i in range(W):
                x = xc(i)
                wg = ti.f64(S[s(b, GT, par, i)]) * O.half_weight(x, side)
                dx = x - X
                sv += wg * dx * dx
            PR[b, tt, ch_mass + h] = m
            PR[b, tt, ch_x + h] = X
            PR[b, tt, ch_var + h] = sv / m
        PR[b, tt, ch_sep] = PR[b, tt, ch_xp] - PR[b, tt, ch_x]

    return peaks


def _observe_row(cfg, s, site_moments, xc, peaks):
    """``observe_row``: every observer of one row of one realisation (see the module doc)."""
    O, W, WF = cfg.O, cfg.W, cfg.WF
    nominal, profile, response, fields = cfg.nominal, cfg.profile, cfg.response, cfg.fields
    hist, corr, resp_rows, pres, C_PROF, C_PSH = cfg.hist, cfg.corr, cfg.resp_rows, cfg.pres, cfg.C_PROF, cfg.C_PSH
    ch_cen, ch_cen2, bins, bpu, sbpu, umax, L, periodic, CHF = (cfg.ch_cen, cfg.ch_cen2, cfg.bins, cfg.bpu, cfg.sbpu,
                                                                 cfg.umax, cfg.L, cfg.periodic, cfg.CHF)

    @ti.func
    def observe_row(S: ti.template(), PR: ti.template(), PH: ti.template(), PHC: ti.template(),
                    PC: ti.template(), RS: ti.template(), PP: ti.template(), FW: ti.template(),
                    DX: ti.template(), b, r, t, tt):
        par = t % 2
        nm = nominal[t]   # TPlan.nominal_means: exact also under a sandpile
        if ti.static(profile):
            m, m2 = site_moments(S, b, FT, par, 1.0)
            PR[b, tt, C_PROF] = m
            PR[b, tt, C_PROF + 1] = m2
            m, m2 = site_moments(S, b, FX, par, 1.0)
            PR[b, tt, C_PSH] = m
            PR[b, tt, C_PSH + 1] = m2
        if ti.static(response):
            cx = ti.f64(0.0)
            for i in range(W):
                cx += ti.f64(S[s(b, GT, par, i)]) * xc(i)
            PR[b, tt, ch_cen] = cx
            PR[b, tt, ch_cen2] = cx * cx
            peaks(S, PR, b, par, tt)
        if ti.static(hist):
            jh = DX[t, 0]
            if jh >= 0:
                m, m2 = site_moments(S, b, FT, par, nm)
                PH[b, jh, 0] = m
                PH[b, jh, 1] = m2
                m, m2 = site_moments(S, b, FX, par, nm)
                PH[b, jh, 2] = m
                PH[b, jh, 3] = m2
                for k in range(bins + 2):
                    PHC[b, jh, 0, k] = 0
                    PHC[b, jh, 1, k] = 0
                for i in range(W):
                    u = ti.f64(S[s(b, FT, par, i)]) / nm
                    PHC[b, jh, 0, O.hist_bin(u, bpu, bins) + 1] += 1
                    v = ti.f64(S[s(b, FX, par, i)]) / nm
                    PHC[b, jh, 1, O.sxz_bin(v, umax, sbpu, bins) + 1] += 1
        if ti.static(corr):
            jc = DX[t, 1]
            if jc >= 0:
                sd = ti.f64(0.0)
                for i in range(W):
                    sd += ti.f64(S[s(b, FT, par, i)]) - nm
                PC[b, jc, L + 1] = sd / WF
                for x in range(L + 1):
                    a = ti.f64(0.0)
                    if ti.static(periodic):
                        for i in range(W):
                            j = i + x
                            if j >= W:
                                j -= W
                            a += (ti.f64(S[s(b, FT, par, i)]) - nm) * (ti.f64(S[s(b, FT, par, j)]) - nm)
                        PC[b, jc, x] = a / WF
                    else:
                        for i in range(W - x):
                            a += (ti.f64(S[s(b, FT, par, i)]) - nm) * (ti.f64(S[s(b, FT, par, i + x)]) - nm)
                        PC[b, jc, x] = a / ti.f64(W - x)
        if ti.static(resp_rows):
            jr = DX[t, 2]
            if jr >= 0:
                for i in range(W):
                    RS[b, jr, 0, i] = ti.f64(S[s(b, GT, par, i)])
                    RS[b, jr, 1, i] = ti.f64(S[s(b, GX, par, i)])
        if ti.static(pres):
            jp = DX[t, 3]
            if jp >= 0:
                for i in range(W):
                    PP[b, jp, i] = ti.f64(S[s(b, FT, par, i)])
        if ti.static(fields):
            if r < MAX_FIELDS:
                for i in range(W):
                    FW[b, 0, t, i] = ti.f64(S[s(b, FT, par, i)])
                    if ti.static(CHF == 2):
                        FW[b, 1, t, i] = ti.f64(S[s(b, GT, par, i)])

    return observe_row


def make_treduce(plan: TPlan, sp: TSpec) -> types.SimpleNamespace:
    """Kernels ``reduce_rows(PR, AD, nb, t0, nrows)`` and ``finish(PH, PHC, PC, RS, PP, AH, HC, AS, AC, AR, AP, nb)``.

    Accumulators (float64, per granule g): ``AD[g, t, ·]`` the site-moment pairs of PR in place, then
    (mean, M2) of each Welford value; ``AH[g, jh, 0..3]`` moments of u and v; ``HC[g, jh, bin]`` the σzz
    counts (int64); ``AS[g, jh, bin, ·]`` moments of the per-realisation σxz bin fractions;
    ``AC[g, jc, x, ·]``, ``AR[g, jr, 0|1, i, ·]``, ``AP[g, jp, i, ·]`` moments over realisations.
    """
    W = sp.W
    WF = float(W)
    NSITE = sp.C_W                      # PR channels 0 .. C_W - 1 are (mean, M2) site-moment pairs
    NW = len(sp.welford)
    C_W = sp.C_W
    NHD, NCD, NRD, NPD = len(sp.hist_slots), len(sp.corr_slots), len(sp.resp_slots), len(sp.pres_slots)
    L = plan.corr_max_lag
    NB2 = plan.hist_bins + 2

    @ti.func
    def at(P: ti.template(), b, a, c):
        return P[b, a, c]

    @ti.func
    def resp_at(P: ti.template(), b, jc, i):
        return P[b, jc // 2, jc % 2, i]      # jc = 2·jr + ch: response depth jr, channel ch (g_t, g_x)

    welford = over_realisations(at)                             # (1, P[b, a, c], 0) per realisation
    resp_moments = over_realisations(resp_at)
    site_pairs = over_realisations(at, weight=WF, paired=True)  # (W, P[b, a, c], P[b, a, c + 1])

    @ti.kernel
    def reduce_rows(PR: nd(dtype=ti.f64, ndim=3), AD: nd(dtype=ti.f64, ndim=3), nb: ti.i32, t0: ti.i32,
                    nrows: ti.i32):
        for g, tt in ti.ndrange((nb + GRANULE - 1) // GRANULE, nrows):
            t = t0 + tt
            r_a, r_b = granule_range(g, nb)
            for c in ti.static(range(0, NSITE, 2)):
                m, m2 = site_pairs(PR, r_a, r_b, tt, c)
                AD[g, t, c] = m
                AD[g, t, c + 1] = m2
            for k in ti.static(range(NW)):
                m, m2 = welford(PR, r_a, r_b, tt, C_W + k)
                AD[g, t, C_W + 2 * k] = m
                AD[g, t, C_W + 2 * k + 1] = m2

    @ti.kernel
    def finish(PH: nd(dtype=ti.f64, ndim=3), PHC: nd(dtype=ti.i32, ndim=4), PC: nd(dtype=ti.f64, ndim=3),
               RS: nd(dtype=ti.f64, ndim=4), PP: nd(dtype=ti.f64, ndim=3), AH: nd(dtype=ti.f64, ndim=3),
               HC: nd(dtype=ti.i64, ndim=3), AS: nd(dtype=ti.f64, ndim=4), AC: nd(dtype=ti.f64, ndim=4),
               AR: nd(dtype=ti.f64, ndim=5), AP: nd(dtype=ti.f64, ndim=4), nb: ti.i32):
        ng = (nb + GRANULE - 1) // GRANULE
        if ti.static(NHD > 0):
            for g, jh in ti.ndrange(ng, NHD):
                r_a, r_b = granule_range(g, nb)
                for c in ti.static(range(0, 4, 2)):
                    m, m2 = site_pairs(PH, r_a, r_b, jh, c)
                    AH[g, jh, c] = m
                    AH[g, jh, c + 1] = m2
            for g, jh, k in ti.ndrange(ng, NHD, NB2):
                r_a, r_b = granule_range(g, nb)
                total = ti.i64(0)
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                for b in range(r_a, r_b):
                    total += ti.i64(PHC[b, jh, 0, k])
                    m, m2 = chan(n, m, m2, 1.0, ti.f64(PHC[b, jh, 1, k]) / WF, 0.0)
                    n += 1.0
                HC[g, jh, k] = total
                AS[g, jh, k, 0] = m
                AS[g, jh, k, 1] = m2
        if ti.static(NCD > 0):
            for g, jc, x in ti.ndrange(ng, NCD, L + 2):
                r_a, r_b = granule_range(g, nb)
                m, m2 = welford(PC, r_a, r_b, jc, x)
                AC[g, jc, x, 0] = m
                AC[g, jc, x, 1] = m2
        if ti.static(NRD > 0):
            for g, jr, ch, i in ti.ndrange(ng, NRD, 2, W):
                r_a, r_b = granule_range(g, nb)
                m, m2 = resp_moments(RS, r_a, r_b, 2 * jr + ch, i)
                AR[g, jr, ch, i, 0] = m
                AR[g, jr, ch, i, 1] = m2
        if ti.static(NPD > 0):
            for g, jp, i in ti.ndrange(ng, NPD, W):
                r_a, r_b = granule_range(g, nb)
                m, m2 = welford(PP, r_a, r_b, jp, i)
                AP[g, jp, i, 0] = m
                AP[g, jp, i, 1] = m2

    return types.SimpleNamespace(reduce_rows=reduce_rows, finish=finish)
