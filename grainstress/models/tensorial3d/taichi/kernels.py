"""The Taichi kernels of the 2+1-D tensorial model, specialised on one spec (the Warp one's, :class:`T3Spec`).

The same kernels as :mod:`grainstress.models.tensorial3d.warp.kernels` (read its docstring for the
state layout and the gather order): ``top`` and ``step`` parallel over (realisation, line, block
of K grains), ``lines``/``fold`` the per-row reductions in float64, ``hist`` the histogram counts
(integer atomics), ``take`` the first components of a layer (what the host reads back).  The formulae of :mod:`grainstress.models.tensorial3d.formulae.emission` are
inlined as ``ti.func``; Taichi runs with ``fast_math=False`` (:mod:`grainstress.backends.taichi.runtime`),
so the state is the NumPy reference's arithmetic operation by operation.
"""

import types
from functools import lru_cache

import taichi as ti

from grainstress.backends.taichi.layer_draws import make_layer_draws
from grainstress.backends.taichi.prims import namespace, real_type
from grainstress.formulae import observe
from grainstress.formulae.bind import bind_modules
from grainstress.formulae.layer_stars import STARS
from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.tensorial3d.formulae import emission
from grainstress.models.tensorial3d.spec import T3Spec


@lru_cache(maxsize=None)
def _formulae(precision: str):
    return bind_modules([emission, observe], namespace(precision), wrap=ti.func)


def _leg(spec: T3Spec, k: int):
    """``leg(ft, fx, fy, dt, tre, c) -> Vector(f_k, hx_k, hy_k)``: the forces down inclined leg k of one parent;
    ``c`` the constants (inv_n, two_r, tan_psi, two_dh)."""
    real, F = real_type(spec.precision), _formulae(spec.precision)
    ex, ey = STARS[spec.lattice].vectors[k]
    parallel = spec.parallel

    @ti.func
    def leg(ft, fx, fy, dt, tre, c):
        eh = real(0.0)
        if ti.static(ex != 0.0 and ey != 0.0):
            eh = F.along(real(ex), fx, real(ey), fy)
        if ti.static(ex != 0.0 and ey == 0.0):
            eh = F.along_axis(real(ex), fx)
        if ti.static(ex == 0.0):
            eh = F.along_axis(real(ey), fy)
        fk = F.leg_vertical(c[0], dt, ft, c[1], eh)
        h = real(0.0)
        if ti.static(parallel):
            h = F.leg_parallel(c[2], fk)
        else:
            h = F.leg_horizontal(c[0], c[3], eh, tre, ft)
        return ti.Vector([fk, real(ex) * h, real(ey) * h], dt=real)

    return leg


def _child(spec: T3Spec):
    """``child(src, cf, b, j, i, body, c, dt0, tre0) -> Vector(F_t, F_x, F_y)`` of grain (i, j) of channel ``src``."""
    real, F = real_type(spec.precision), _formulae(spec.precision)
    star = STARS[spec.lattice]
    n, W = star.n, spec.width
    legs = [_leg(spec, k) for k in range(n)]
    EX = tuple(e[0] != 0.0 for e in star.vectors)
    EY = tuple(e[1] != 0.0 for e in star.vectors)
    FX, FY = EX.index(True), EY.index(True)
    DI = tuple(o[0] for o in star.offsets)
    DJ = tuple(o[1] for o in star.offsets)
    random, periodic = spec.random, spec.periodic

    @ti.func
    def coef(cf: ti.template(), b, j, i, dt0, tre0):
        dt = dt0
        tre = tre0
        if ti.static(random == "p"):
            dt = cf[3, b, j, i]
        if ti.static(random == "eta"):
            tre = cf[3, b, j, i]
        return ti.Vector([dt, tre], dt=real)

    @ti.func
    def child(src: ti.template(), cf: ti.template(), b, j, i, body, c, dt0, tre0):
        ft = src[0, b, j, i]
        fx = src[1, b, j, i]
        fy = src[2, b, j, i]
        q = coef(cf, b, j, i, dt0, tre0)
        st = real(0.0)
        sx = real(0.0)
        sy = real(0.0)
        for k in ti.static(range(n)):
            v = legs[k](ft, fx, fy, q[0], q[1], c)
            if ti.static(k == 0):
                st = v[0]
            else:
                st = st + v[0]
            if ti.static(k == FX):
                sx = v[1]
            if ti.static(EX[k] and k != FX):
                sx = sx + v[1]
            if ti.static(k == FY):
                sy = v[2]
            if ti.static(EY[k] and k != FY):
                sy = sy + v[2]
        nt = body + F.rest(ft, st)
        nx = F.rest(fx, sx)
        ny = F.rest(fy, sy)
        for k in ti.static(range(n)):
            pi = i - DI[k]
            pj = j - DJ[k]
            inside = 1
            if ti.static(periodic):      # |di|, |dj| <= 1: one compare and select per axis, no division
                pi = ti.select(pi < 0, pi + W, ti.select(pi >= W, pi - W, pi))
                pj = ti.select(pj < 0, pj + W, ti.select(pj >= W, pj - W, pj))
            else:
                if pi < 0 or pi >= W or pj < 0 or pj >= W:
                    inside = 0
            if inside == 1:
                pq = coef(cf, b, pj, pi, dt0, tre0)
                v = legs[k](src[0, b, pj, pi], src[1, b, pj, pi], src[2, b, pj, pi], pq[0], pq[1], c)
                nt = nt + v[0]
                if ti.static(EX[k]):
                    nx = nx + v[1]
                if ti.static(EY[k]):
                    ny = ny + v[2]
        return ti.Vector([nt, nx, ny], dt=real)

    return child


@lru_cache(maxsize=32)
def build(spec: T3Spec) -> types.SimpleNamespace:
    """Every kernel of ``spec`` (compiled by Taichi on first call)."""
    return types.SimpleNamespace(spec=spec, **_state_kernels(spec), **_reductions(spec))


def _state_kernels(spec: T3Spec) -> dict:
    """``top`` and ``step`` (module docstring)."""
    real, W, K = real_type(spec.precision), spec.width, spec.K
    F = _formulae(spec.precision)
    child = _child(spec)
    random, resp, ov = spec.random, spec.response, spec.overload
    nblk = spec.blocks
    ov_draws = make_layer_draws(spec.precision, 1, STREAM_OVERLOAD, spec.rng)
    cf_draws = make_layer_draws(spec.precision, 1, spec.stream, spec.rng)
    S = ti.types.ndarray(dtype=real, ndim=4)
    V = ti.types.vector(4, real)

    @ti.func
    def draw(u, c, p_max, c0sq, eta_amp):
        v = real(0.0)
        if ti.static(random == "p"):
            v = F.three_leg_spread(F.p_uniform(u, p_max))
        if ti.static(random == "eta"):
            v = F.two_r_times(c[1], F.eta_uniform(u, c0sq, eta_amp))
        return v

    @ti.kernel
    def top(f: S, g: S, B: ti.i32, r0: ti.i32, drawn: ti.i32, seed: ti.u32, wg: real, ov_add: real, ov_amp: real,
            c: V, p_max: real, c0sq: real, eta_amp: real, src_i: ti.i32, src_j: ti.i32):
        for b, j, blk in ti.ndrange(B, W, nblk):
            r = r0 + b
            uo = ti.Matrix.zero(real, K, 1)
            if ti.static(ov == "random"):
                uo = ov_draws(seed, r, 0, j, blk)
            uc = ti.Matrix.zero(real, K, 1)
            if ti.static(random != ""):
                if drawn != 0:
                    uc = cf_draws(seed, r, 0, j, blk)
            for s in ti.static(range(K)):
                i = blk * K + s
                if i < W:
                    v = wg
                    if ti.static(ov == "uniform"):
                        v = v + ov_add
                    if ti.static(ov == "random"):
                        v = v + (ov_add + ov_amp * (real(2.0) * uo[s, 0] - real(1.0)))
                    f[0, b, j, i] = v
                    f[1, b, j, i] = real(0.0)
                    f[2, b, j, i] = real(0.0)
                    if ti.static(random != ""):
                        if drawn != 0:
                            f[3, b, j, i] = draw(uc[s, 0], c, p_max, c0sq, eta_amp)
                    if ti.static(resp):
                        gv = real(0.0)
                        if i == src_i and j == src_j:
                            gv = real(1.0)
                        g[0, b, j, i] = gv
                        g[1, b, j, i] = real(0.0)
                        g[2, b, j, i] = real(0.0)

    @ti.kernel
    def step(fs: S, fd: S, gs: S, gd: S, B: ti.i32, t: ti.i32, r0: ti.i32, drawn: ti.i32, seed: ti.u32, wg: real,
             c: V, dt0: real, tre0: real, p_max: real, c0sq: real, eta_amp: real):
        for b, j, blk in ti.ndrange(B, W, nblk):
            uc = ti.Matrix.zero(real, K, 1)
            if ti.static(random != ""):
                if drawn != 0:
                    uc = cf_draws(seed, r0 + b, t + 1, j, blk)
            for s in ti.static(range(K)):
                i = blk * K + s
                if i < W:
                    v = child(fs, fs, b, j, i, wg, c, dt0, tre0)
                    fd[0, b, j, i] = v[0]
                    fd[1, b, j, i] = v[1]
                    fd[2, b, j, i] = v[2]
                    if ti.static(random != ""):
                        if drawn != 0:
                            fd[3, b, j, i] = draw(uc[s, 0], c, p_max, c0sq, eta_amp)
                    if ti.static(resp):
                        w = child(gs, fs, b, j, i, real(0.0), c, dt0, tre0)
                        gd[0, b, j, i] = w[0]
                        gd[1, b, j, i] = w[1]
                        gd[2, b, j, i] = w[2]

    return {"top": top, "step": step}


def _reductions(spec: T3Spec) -> dict:
    """``lines``, ``fold``, ``hist`` and ``take`` (module docstring), in float64."""
    real, W = real_type(spec.precision), spec.width
    O = _formulae("float64")
    S = ti.types.ndarray(dtype=real, ndim=4)
    F2 = ti.types.ndarray(dtype=ti.f64, ndim=2)
    F3 = ti.types.ndarray(dtype=ti.f64, ndim=3)
    I3 = ti.types.ndarray(dtype=ti.i32, ndim=3)

    @ti.kernel
    def lines(f: S, B: ti.i32, mode: ti.i32, mean: F2, X: F2, Y: F2, R2: F2, out: F3):
        for b, j in ti.ndrange(B, W):
            s0 = ti.f64(0.0)
            s1 = ti.f64(0.0)
            s2 = ti.f64(0.0)
            for i in range(W):
                a = ti.cast(f[0, b, j, i], ti.f64)
                if mode == 2:
                    s0 = s0 + a * X[j, i]
                    s1 = s1 + a * Y[j, i]
                    s2 = s2 + a * R2[j, i]
                else:
                    x = ti.cast(f[1, b, j, i], ti.f64)
                    y = ti.cast(f[2, b, j, i], ti.f64)
                    if mode == 1:
                        a = a - mean[0, b]
                        x = x - mean[1, b]
                        y = y - mean[2, b]
                        a = a * a
                        x = x * x
                        y = y * y
                    s0 = s0 + a
                    s1 = s1 + x
                    s2 = s2 + y
            out[0, b, j] = s0
            out[1, b, j] = s1
            out[2, b, j] = s2

    @ti.kernel
    def fold(lin: F3, B: ti.i32, count: ti.f64, row: ti.i32, out: F3, mean: F2):
        for c, b in ti.ndrange(3, B):
            s = ti.f64(0.0)
            for j in range(W):
                s = s + lin[c, b, j]
            out[row, b, c] = s / count
            mean[c, b] = s / count

    @ti.kernel
    def hist(f: S, B: ti.i32, nominal: ti.f64, bpu: ti.f64, bins: ti.i32, hd: ti.i32, counts: I3):
        for b, j in ti.ndrange(B, W):
            for i in range(W):
                u = ti.cast(f[0, b, j, i], ti.f64) / nominal
                k = O.hist_bin(u, bpu, bins) + 1
                ti.atomic_add(counts[hd, b, k], 1)

    @ti.kernel
    def take(f: S, B: ti.i32, n: ti.i32, out: S):
        for c, b, j, i in ti.ndrange(n, B, W, W):
            out[c, b, j, i] = f[c, b, j, i]

    return {"lines": lines, "fold": fold, "hist": hist, "take": take}
