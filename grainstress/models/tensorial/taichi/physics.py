"""The tensorial row step as ``ti.func``: top row, per-grain coefficients, emission window.

Mirrors :class:`grainstress.models.tensorial.numpy.TKernel` operation for
operation, with the formulae of :mod:`grainstress.models.tensorial.formulae.emission` and
:mod:`grainstress.models.tensorial.formulae.noise` bound to ``ti`` (:func:`.tensorial_spec.tphysics`):

* top row: F_t = body + overload, F_x = 0; response g_t = δ(i - source), g_x = 0;
* coefficients (d_t, d_x, η, η', μ, μ') of parent (t, i): constants inline,
  side textures μ·sign(i - centre) inline, the varying ones read from the
  coefficient rows ``CB`` filled by :func:`coef_rows` (random p: every row,
  stream ``STREAM_P``; de Gennes noises: once per block of ``corr_rows``
  rows, stream ``STREAM_COEF``, Philox column index = noise column
  i // corr_columns, K noise columns per call; a ``band`` noise: its M
  phases u_n once per block of rows into its phase row of ``CB``
  (``band_block``), then its field Σ_n band_mode((n i mod W)/W, u_n) per
  column (``band_column``), both as the NumPy reference, see below);
* emission (eqs. ``equiF1bis``/``equiF2bis`` discretised): one pass over the
  children j = 0..W-1 with a window of three parents in registers, child
  j = body + T(+1) of j-1 + T(0) of j + T(-1) of j+1 (:func:`tensorial.child`
  order); a parent's legs are computed once per row for both channels.
  The row-parallel design uses ``child`` instead: each child recomputes its
  three parents' legs (the same operations, so the same bits).

Band noises (law ``band``, ``TSpec.band``; nothing of them is compiled into a plan without one): the
phases u_n (n = 1..M) of realisation r and block row t // ℓ_t are the uniforms the NumPy reference draws
as ``_uniforms(rs, t // ℓ_t, d, STREAM_COEF, M)``: column n - 1 of a row of M columns, word (n - 1) % K
of the Philox call with counter ((n - 1) // K, t // ℓ_t, d, ``STREAM_COEF``) and key (seed, r); with
antithetic pairs (``TSpec.antithetic``) the key is (seed, r // 2) and the phase
``antithetic_phase(u, r % 2)``.  ``band_block`` makes one of the ⌈M/K⌉ calls and stores its phases in
the noise's phase row of ``CB`` (columns 0..M-1); ``band_column`` then sums, at column i, in increasing n
from the first mode (NumPy's ``sum(axis=1)``), band_mode(φ_n, u_n) with φ_n = (n i mod W)/W computed as
the reference does (the integer n i mod W, updated by adding i and subtracting W at most once, then one
float64 division rounded to the run's precision), and writes noise_band(sum, σ, M) into the rows of the
coefficients that read the noise (a shared noise is summed once).  The sweep calls both per realisation
in turn; the rows design runs them as two launches' loops, over (realisation, call) then (realisation,
column).

Blocks (``top_block``, ``p_block``, ``noise_block``) each make the Philox calls
of K neighbouring columns (K = 4 in float32, 2 in float64), so both designs
count the same evaluations.

State ``S``: flat, b first (index b·CH·2·W + (ch·2 + parity)·W + i), or, for the
CUDA sweep (``b_last``), two-dimensional [(ch·2 + parity)·W + i, b], so that
neighbouring threads (realisations) touch neighbouring addresses; the
coefficient rows ``CB`` likewise ([k·W + i] after b, or [k·W + i, b]).
"""

import types

import taichi as ti

from grainstress.formulae.philox import GENERATORS
from grainstress.models.tensorial.plan import STREAM_COEF, STREAM_OVERLOAD, STREAM_P, TPlan
from grainstress.backends.taichi.index import flat_index, state_index
from grainstress.backends.taichi.prims import real_type
from grainstress.models.tensorial.taichi.spec import TSpec, tgeometry, tphysics
from grainstress.models.tensorial.taichi.tension import tension_rule

FT, FX, GT, GX = 0, 1, 2, 3



def make_tphysics(plan: TPlan, sp: TSpec, b_last: bool = False) -> types.SimpleNamespace:
    """The row step's ``ti.func`` for ``plan``; ``b_last``: S and CB stored (offset, b) (the CUDA sweep)."""
    cfg = _constants(plan, sp, b_last)
    block_uniforms = _block_uniforms(cfg)
    body, top_block, top = _top_row(cfg, block_uniforms)
    band_block, band_column = _band(cfg, block_uniforms)
    p_block, noise_block, coef_rows = _coefficient_rows(cfg, block_uniforms, band_block, band_column)
    legs = _legs(cfg)
    emit_row, child, outflow = _emission(cfg, body, legs)
    return types.SimpleNamespace(s=cfg.s, top=top, top_block=top_block, p_block=p_block, noise_block=noise_block,
                                 band_block=band_block, band_column=band_column,
                                 child=child, outflow=outflow, coef_rows=coef_rows, emit_row=emit_row,
                                 top_draws=1 if cfg.ov_kind == "random" else 0)


def _constants(plan: TPlan, sp: TSpec, b_last: bool) -> types.SimpleNamespace:
    """The plan's numbers and shapes that the ``ti.func`` read as compile-time constants, and the state
    and coefficient-row index functions."""
    F = tphysics(plan.precision)
    G = tgeometry()
    # run.rng (philox4x32-10 unless the plan names another generator of formulae.philox)
    philox = getattr(F, GENERATORS.get(getattr(plan, "rng", "philox4x32-10"), "philox4x32_10"))
    real = real_type(plan.precision)
    W, K, CH, NBLK = sp.W, sp.K, sp.CH, sp.NBLK
    NV = len(sp.varying)
    periodic, response = plan.periodic, plan.response
    f32 = plan.precision.single
    gw = plan.grain_weight
    pile = bool(plan.pile_c)
    pile_c, pile_cap, pile_x = plan.pile_c, plan.pile_cap, plan.pile_center
    ov = plan.overload
    ov_kind = ov.kind
    B0, A0s3, ov_mean, pt_col, pt_mag = ov.terms()
    src = plan.response_source
    r_lat = plan.r
    random_p, p_value, tan2 = plan.random_p, plan.p_value, plan.tan2
    lt, lx = plan.corr_rows, plan.corr_columns
    NBN, NKB = sp.NBN, sp.NKB
    draws = sp.noise_draws
    ND = len(draws)
    coef = plan.coef
    randoms = [c for c in plan.coefs if c.kind == "random" and c.law != "band"]
    # per random coefficient read per noise column: (CB row, law, mean, scale, sigma, zmax, index of u1 in
    # draws, of u2)
    rnd = [(sp.varying.index(c.name), c.law, c.mean, c.scale, c.sigma, c.zmax, draws.index(c.draws[0]),
            draws.index(c.draws[-1])) for c in randoms]
    # per band noise (sp.band order): (draw, modes, its phase row NV + j, first Philox call of its phases
    # among the band_calls of a block row, its calls, the (CB row, mean, scale, sigma) of its coefficients)
    band, first = [], 0
    for j, ((d, modes), calls) in enumerate(zip(sp.band, sp.band_calls)):
        users = tuple((sp.varying.index(c.name), c.mean, c.scale, c.sigma) for c in plan.coefs
                      if c.kind == "random" and c.law == "band" and c.draws[0] == d)
        band.append((d, modes, NV + j, first, calls, users))
        first += calls

    s = state_index(b_last, CH, W)
    cb = flat_index(b_last, max(sp.NCB, 1), W)      # coefficient rows (then band phase rows): [b, k, i] flat
    return types.SimpleNamespace(
        plan=plan, sp=sp, F=F, G=G, philox=philox, real=real, W=W, K=K, CH=CH, NBLK=NBLK, NV=NV,
        periodic=periodic, response=response, f32=f32, gw=gw, pile=pile, pile_c=pile_c, pile_cap=pile_cap,
        pile_x=pile_x, ov_kind=ov_kind, B0=B0, A0s3=A0s3, ov_mean=ov_mean, pt_col=pt_col, pt_mag=pt_mag,
        src=src, r_lat=r_lat, random_p=random_p, p_value=p_value, tan2=tan2, lt=lt, lx=lx, NBN=NBN, NKB=NKB,
        draws=draws, ND=ND, coef=coef, rnd=rnd, band=band, NBC=first, anti=plan.antithetic, s=s, cb=cb)


def _block_uniforms(cfg):
    """``block_uniforms(seed, r, row, blk, d, stream)``: the K uniforms of one Philox call."""
    philox, F, real, K, f32 = cfg.philox, cfg.F, cfg.real, cfg.K, cfg.f32

    @ti.func
    def block_uniforms(seed, r, row, blk, d, stream: ti.template()):
        """The K uniforms of one Philox call: counter (blk, row, d, stream), key (seed, r) (formulae.uniform)."""
        x0, x1, x2, x3 = philox(ti.u32(blk), ti.u32(row), ti.u32(d), ti.u32(stream), seed, ti.u32(r))
        u = ti.Vector.zero(real, K)
        if ti.static(f32):
            u[0] = F.u01_f32(x0)
            u[1] = F.u01_f32(x1)
            u[2] = F.u01_f32(x2)
            u[3] = F.u01_f32(x3)
        else:
            u[0] = F.u01_f64(x0, x1)
            u[1] = F.u01_f64(x2, x3)
        return u

    return block_uniforms


def _top_row(cfg, block_uniforms):
    """(``body``, ``top_block``, ``top``): the grain weight, and row 0 by blocks of K columns."""
    F, G, real, W = cfg.F, cfg.G, cfg.real, cfg.W
    K, NBLK, s, response, src = cfg.K, cfg.NBLK, cfg.s, cfg.response, cfg.src
    gw, pile, pile_c, pile_cap, pile_x = cfg.gw, cfg.pile, cfg.pile_c, cfg.pile_cap, cfg.pile_x
    ov_kind, B0, A0s3, ov_mean, pt_col, pt_mag = cfg.ov_kind, cfg.B0, cfg.A0s3, cfg.ov_mean, cfg.pt_col, cfg.pt_mag

    @ti.func
    def body(t, i):
        """Grain weight of column i of row t: w_g, or w_g inside the pile |i - x_c| <= c (t + cap) (eq. ``eps``)."""
        w = real(gw)
        if ti.static(pile):
            inside = G.inside_pile(G.pile_x(i, 0.0, pile_x), pile_c, t, pile_cap)
            w = F.pile_body(inside, real(gw))
        return w

    @ti.func
    def top_block(S: ti.template(), b, r, blk, seed):
        """Row 0 of columns blk·K ..; returns the Philox evaluations made (1 with a random overload)."""
        calls = 0
        u = ti.Vector.zero(real, K)
        if ti.static(ov_kind == "random"):
            u = block_uniforms(seed, r, 0, blk, 0, STREAM_OVERLOAD)
            calls += 1
        for lane in ti.static(range(K)):
            i = blk * K + lane
            if i < W:
                w = body(0, i)
                if ti.static(ov_kind == "uniform"):
                    w = w + real(B0)
                if ti.static(ov_kind == "random"):
                    w = w + (real(ov_mean) + real(A0s3) * (real(2.0) * u[lane] - real(1.0)))
                if ti.static(ov_kind == "point"):
                    if i == pt_col:
                        w = w + real(pt_mag)
                S[s(b, FT, 0, i)] = w
                S[s(b, FX, 0, i)] = real(0.0)
                if ti.static(response):
                    S[s(b, GT, 0, i)] = ti.select(i == src, real(1.0), real(0.0))
                    S[s(b, GX, 0, i)] = real(0.0)
        return calls

    @ti.func
    def top(S: ti.template(), b, r, seed):
        """Row 0; returns the Philox evaluations made."""
        calls = 0
        for blk in range(NBLK):
            calls += top_block(S, b, r, blk, seed)
        return calls

    return body, top_block, top


def _random_value(F, real, law, mean, scale, sigma, zmax, d1, d2):
    """A ti.func(u): one random coefficient from its uniforms (the law's formula of models/tensorial/formulae)."""
    @ti.func
    def value(u):
        """The coefficient mean + scale·v from its uniforms u (a Vector over ``draws``)."""
        v = real(0.0)
        if ti.static(law == "uniform"):
            v = F.noise_uniform(u[d1], real(sigma))
        elif ti.static(law == "gaussian"):
            v = F.noise_gaussian(u[d1], u[d2], real(sigma), real(zmax))
        else:
            v = F.noise_angle(u[d1], real(sigma))
        return F.coefficient(real(mean), real(scale), v)
    return value


def _band(cfg, block_uniforms):
    """(``band_block``, ``band_column``): the band noises' phases and fields (module docstring); (None, None)
    for a plan without a band noise."""
    F, real, W, K, lt, cb = cfg.F, cfg.real, cfg.W, cfg.K, cfg.lt, cfg.cb
    band, anti, NB = cfg.band, cfg.anti, len(cfg.band)
    if not NB:
        return None, None

    @ti.func
    def band_block(CB: ti.template(), b, r, t, c, seed):
        """Philox call c (0 .. NBC-1, the band noises' calls in turn) of the phases of realisation r for the
        block row t // ℓ_t -> the noise's phase row of CB, columns (c - first)·K .. (< M)."""
        key = r
        odd = real(0.0)
        if ti.static(anti):
            key = r // 2
            odd = ti.cast(r % 2, real)
        for j in ti.static(range(NB)):
            d, modes, row, first, calls = ti.static(band[j][:5])
            if c >= first and c < first + calls:
                u = block_uniforms(seed, key, t // lt, c - first, d, STREAM_COEF)
                for lane in ti.static(range(K)):
                    n = (c - first) * K + lane
                    if n < modes:
                        ph = u[lane]
                        if ti.static(anti):
                            ph = F.antithetic_phase(ph, odd)
                        CB[cb(b, row, n)] = ph

    @ti.func
    def band_column(CB: ti.template(), b, i):
        """The band noises' coefficients of parent i: Σ_n band_mode((n i mod W)/W, u_n), n = 1..M in turn."""
        for j in ti.static(range(NB)):
            modes, row, users = ti.static(band[j][1], band[j][2], band[j][5])
            w = W                           # W as a variable: k an integer, den its float64
            den = ti.cast(w, ti.f64)
            k = 0                           # n i mod W for n = m + 1
            s = real(0.0)
            for m in range(modes):
                k = k + i
                if k >= w:
                    k = k - w
                s = s + F.band_mode(ti.cast(ti.cast(k, ti.f64) / den, real), CB[cb(b, row, m)])
            for q in ti.static(range(len(users))):
                crow, mean, scale, sigma = ti.static(users[q])
                CB[cb(b, crow, i)] = F.coefficient(real(mean), real(scale),
                                                   F.noise_band(s, real(sigma), real(float(modes))))

    return band_block, band_column


def _coefficient_rows(cfg, block_uniforms, band_block, band_column):
    """(``p_block``, ``noise_block``, ``coef_rows``): the varying coefficients of a row's parents, into CB."""
    F, real, W, K, NBLK, cb, sp = cfg.F, cfg.real, cfg.W, cfg.K, cfg.NBLK, cfg.cb, cfg.sp
    random_p, p_value, tan2, lt, lx = cfg.random_p, cfg.p_value, cfg.tan2, cfg.lt, cfg.lx
    NBN, NKB, draws, ND = cfg.NBN, cfg.NKB, cfg.draws, cfg.ND
    rnd = cfg.rnd
    NB, NBC = len(cfg.band), cfg.NBC
    rnd_rows = [x[0] for x in rnd]
    rnd_values = [_random_value(F, real, *x[1:]) for x in rnd]
    kd = sp.varying.index("dt") if random_p else -1
    ke = sp.varying.index("eta") if random_p else -1

    @ti.func
    def p_block(CB: ti.template(), b, r, t, blk, seed):
        """Three-leg p of the parents blk·K .. of row t -> d_t, η rows of CB (one Philox call)."""
        u = block_uniforms(seed, r, t, blk, 0, STREAM_P)
        for lane in ti.static(range(K)):
            i = blk * K + lane
            if i < W:
                pp = F.p_uniform(u[lane], real(p_value))
                CB[cb(b, kd, i)] = F.three_leg_spread(pp)
                CB[cb(b, ke, i)] = F.three_leg_eta(pp, real(tan2))

    @ti.func
    def noise_block(CB: ti.template(), b, r, t, kb, seed):
        """Random coefficients of noise columns kb·K .. (block row t // ℓ_t) -> CB; ND Philox calls."""
        U = ti.Matrix.zero(real, K, max(ND, 1))
        for j in ti.static(range(ND)):
            u = block_uniforms(seed, r, t // lt, kb, draws[j], STREAM_COEF)
            for lane in ti.static(range(K)):
                U[lane, j] = u[lane]
        for lane in ti.static(range(K)):
            n = kb * K + lane
            if n < NBN:
                u = ti.Vector([U[lane, j] for j in ti.static(range(ND))])
                for k in ti.static(range(len(rnd))):
                    val = rnd_values[k](u)
                    for i in range(n * lx, ti.min(n * lx + lx, W)):
                        CB[cb(b, rnd_rows[k], i)] = val

    @ti.func
    def coef_rows(CB: ti.template(), b, r, t, seed):
        """Fill the varying coefficients of row t's parents into CB; returns the Philox evaluations made."""
        calls = 0
        if ti.static(random_p):
            for blk in range(NBLK):
                p_block(CB, b, r, t, blk, seed)
            calls += NBLK
        if ti.static(ND > 0):
            if t % lt == 0:
                for kb in range(NKB):
                    noise_block(CB, b, r, t, kb, seed)
                calls += ND * NKB
        if ti.static(NB > 0):
            if t % lt == 0:
                for c in range(NBC):
                    band_block(CB, b, r, t, c, seed)
                for i in range(W):
                    band_column(CB, b, i)
                calls += NBC
        return calls

    return p_block, noise_block, coef_rows


def _coefficient(cfg, name: str):
    """A ti.func(CB, b, i) -> the coefficient ``name`` of parent i (None: absent, compiled out)."""
    F, real, cb, sp, plan = cfg.F, cfg.real, cfg.cb, cfg.sp, cfg.plan

    def _from_row(k):
        @ti.func
        def value(CB: ti.template(), b, i):
            return CB[cb(b, k, i)]
        return value

    def _constant(x):
        @ti.func
        def value(CB: ti.template(), b, i):
            return real(x)
        return value

    def _side(mean, centre):
        @ti.func
        def value(CB: ti.template(), b, i):
            return F.coefficient(real(0.0), real(mean), F.side_sign(i, centre))
        return value

    if name in sp.varying:
        return _from_row(sp.varying.index(name))
    if name in ("dt", "dx"):
        return _constant(plan.spread_t if name == "dt" else plan.spread_x)
    co = cfg.coef[name]
    if co.kind == "constant":
        return None if (co.is_zero and name in ("mu", "mu_prime")) else _constant(co.mean)
    return _side(co.mean, co.centre)


def _legs(cfg):
    """``legs(S, CB, b, par, p, ct, cx)``: the six legs of parent p of a row in channels (ct, cx)."""
    F, real, s, r_lat = cfg.F, cfg.real, cfg.s, cfg.r_lat
    v_dt, v_dx, v_eta, v_etap, v_mu, v_mup = (_coefficient(cfg, n) for n in ("dt", "dx", "eta", "eta_prime", "mu",
                                                                           "mu_prime"))
    has_mu, has_mup = v_mu is not None, v_mup is not None
    nt = cfg.plan.no_tension != ""
    rule = tension_rule(F, real, cfg.plan.no_tension == "arch") if nt else None

    @ti.func
    def legs(S: ti.template(), CB: ti.template(), b, par, p, ct: ti.template(), cx: ti.template()):
        """(T_t(+1), T_t(0), T_t(-1), T_x(+1), T_x(0), T_x(-1)) of parent p in channels (ct, cx); with a
        no-tension rule (:mod:`.tension`) decided on the loaded channel's legs."""
        o = outer(S, CB, b, par, p, ct, cx)
        out = ti.Vector.zero(real, 6)
        if ti.static(nt):
            ld = o
            if ti.static(ct != FT):
                ld = outer(S, CB, b, par, p, FT, FX)
            out = rule(ld, o)
        else:
            out = ti.Vector([o[2], F.emit_rest(o[0], o[2], o[3]), o[3], o[4], F.emit_rest(o[1], o[4], o[5]), o[5]])
        return out

    @ti.func
    def outer(S: ti.template(), CB: ti.template(), b, par, p, ct: ti.template(), cx: ti.template()):
        """(F_t, F_x, T_t(+1), T_t(-1), T_x(+1), T_x(-1)) of parent p in channels (ct, cx)."""
        ft = S[s(b, ct, par, p)]
        fx = S[s(b, cx, par, p)]
        etap = v_etap(CB, b, p)
        eta = v_eta(CB, b, p)
        rft = real(0.0)
        rfx = real(0.0)
        if ti.static(has_mup):
            rft = F.scaled_flux2(real(r_lat), etap, fx, v_mup(CB, b, p), ft)
        else:
            rft = F.scaled_flux(real(r_lat), etap, fx)
        if ti.static(has_mu):
            rfx = F.scaled_flux2(real(r_lat), eta, ft, v_mu(CB, b, p), fx)
        else:
            rfx = F.scaled_flux(real(r_lat), eta, ft)
        dt = v_dt(CB, b, p)
        dx = v_dx(CB, b, p)
        tpt = F.emit_plus(dt, ft, rft)
        tmt = F.emit_minus(dt, ft, rft)
        tpx = F.emit_plus(dx, fx, rfx)
        tmx = F.emit_minus(dx, fx, rfx)
        return ti.Vector([ft, fx, tpt, tmt, tpx, tmx])

    return legs


def _emission(cfg, body, legs):
    """(``emit_row``, ``child``, ``outflow``): a row's children in one pass (sweep), one child from its
    three parents (rows), and the outflow of open sides."""
    F, real, W, s, periodic, response = cfg.F, cfg.real, cfg.W, cfg.s, cfg.periodic, cfg.response

    @ti.func
    def emit_row(S: ti.template(), CB: ti.template(), b, t):
        """Row t+1 from row t; returns the outflow (F_t left, F_t right, F_x left, F_x right) in float64."""
        par = t % 2
        dst = 1 - par
        zero = ti.Vector.zero(real, 6)
        prev = zero
        prev_g = zero
        if ti.static(periodic):
            prev = legs(S, CB, b, par, W - 1, FT, FX)
            if ti.static(response):
                prev_g = legs(S, CB, b, par, W - 1, GT, GX)
        cur = legs(S, CB, b, par, 0, FT, FX)
        cur_g = zero
        if ti.static(response):
            cur_g = legs(S, CB, b, par, 0, GT, GX)
        first = cur
        first_g = cur_g
        for j in range(W):
            nxt = zero
            nxt_g = zero
            if j + 1 < W:
                nxt = legs(S, CB, b, par, j + 1, FT, FX)
                if ti.static(response):
                    nxt_g = legs(S, CB, b, par, j + 1, GT, GX)
            else:
                if ti.static(periodic):
                    nxt = first
                    nxt_g = first_g
            S[s(b, FT, dst, j)] = F.child(body(t + 1, j), prev[0], cur[1], nxt[2])
            S[s(b, FX, dst, j)] = F.child(real(0.0), prev[3], cur[4], nxt[5])
            if ti.static(response):
                S[s(b, GT, dst, j)] = F.child(real(0.0), prev_g[0], cur_g[1], nxt_g[2])
                S[s(b, GX, dst, j)] = F.child(real(0.0), prev_g[3], cur_g[4], nxt_g[5])
            prev = cur
            prev_g = cur_g
            cur = nxt
            cur_g = nxt_g
        # after the loop prev holds parent W-1: its T(+1) leaves on the right; parent 0's T(-1) on the left
        return ti.f64(first[2]), ti.f64(prev[0]), ti.f64(first[5]), ti.f64(prev[3])

    @ti.func
    def child(S: ti.template(), CB: ti.template(), b, t, j):
        """Child j of row t+1 from its three parents (legs recomputed: the same bits as ``emit_row``)."""
        par = t % 2
        dst = 1 - par
        zero = ti.Vector.zero(real, 6)
        jl = j - 1
        jr = j + 1
        if ti.static(periodic):
            jl = ti.select(jl < 0, W - 1, jl)
            jr = ti.select(jr >= W, 0, jr)
        left = zero
        right = zero
        left_g = zero
        right_g = zero
        if jl >= 0:
            left = legs(S, CB, b, par, jl, FT, FX)
            if ti.static(response):
                left_g = legs(S, CB, b, par, jl, GT, GX)
        if jr < W:
            right = legs(S, CB, b, par, jr, FT, FX)
            if ti.static(response):
                right_g = legs(S, CB, b, par, jr, GT, GX)
        own = legs(S, CB, b, par, j, FT, FX)
        S[s(b, FT, dst, j)] = F.child(body(t + 1, j), left[0], own[1], right[2])
        S[s(b, FX, dst, j)] = F.child(real(0.0), left[3], own[4], right[5])
        if ti.static(response):
            own_g = legs(S, CB, b, par, j, GT, GX)
            S[s(b, GT, dst, j)] = F.child(real(0.0), left_g[0], own_g[1], right_g[2])
            S[s(b, GX, dst, j)] = F.child(real(0.0), left_g[3], own_g[4], right_g[5])

    @ti.func
    def outflow(S: ti.template(), CB: ti.template(), b, t):
        """(F_t left, F_t right, F_x left, F_x right) leaving row t's parents (open sides), float64."""
        par = t % 2
        first = legs(S, CB, b, par, 0, FT, FX)
        last = legs(S, CB, b, par, W - 1, FT, FX)
        return ti.f64(first[2]), ti.f64(last[0]), ti.f64(first[5]), ti.f64(last[3])

    return emit_row, child, outflow
