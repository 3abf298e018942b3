"""The Warp kernels of the 2+1-D tensorial model, specialised on one :class:`~.spec.T3Spec` (one module).

State: ``f`` (components, B, W, W) of the loaded channel, [component][realisation][y][x], with
component 3 the grain's drawn coefficient (d_t or 2rη) when the spec draws one; ``g`` (3, B, W, W)
the response channel.  Two buffers per channel, swapped every row.

* ``top`` (B, W, blocks): row 0, F_t = w_g + overload, F_h = 0, g_t = δ at the source, and the
  row's drawn coefficients;
* ``step`` (B, W, blocks): row t+1 from row t, one thread per K grains of a line (the K grains one
  Philox call serves, K = 4 in float32, 2 in float64).  Each child gathers: body + the vertical
  leg of its own parent (whose n inclined legs it evaluates for the remainder) + leg k of the
  parent at (i - di_k, j - dj_k), in increasing k, exactly the NumPy reference's order
  (:mod:`grainstress.models.tensorial3d.numpy`); with a drawn coefficient it also draws those
  of its own grains for the row below (counter (i // K, t + 1, 2^8·j, stream)), so one call per K
  grains per row and none for the bottom row.  The response channel shares the coefficients.
  Per child: 2n leg evaluations, reads of 3 (+1) values of n + 1 parents (neighbouring threads
  share them through the caches) and 3 (+1) writes: the step streams the layer once per row,
  24 (32 with a drawn coefficient) bytes per grain in float32;
* ``lines`` (B, W): per line of a layer, Σ_i of F_t, F_x, F_y (``mode`` 0), of their squared
  deviations from the realisation's means (1), or of g_t·(x, y, |r|²) (2), in float64;
  ``fold`` (3, B): Σ_j of the lines, in increasing j, divided by ``count`` (W² for the means, 1
  for sums), into row t's slot of a per-row output and into ``mean`` (read by the next ``lines``);
* ``hist`` (B, W): the σzz/<σzz>_d bin of every grain of a layer (the ``hist_bin`` formula),
  counted with integer atomics (exact in any order).

No float atomics; FMA contraction off (``fuse_fp``), so every state value is the reference's
arithmetic operation by operation.
"""

import hashlib
import types
from functools import lru_cache

import warp as wp

from grainstress.backends.warp import philox
from grainstress.backends.warp.prims import REAL
from grainstress.formulae.layer_stars import STARS
from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.tensorial3d.warp.spec import PARAMS, TF3, T3Spec

MODULE_OPTIONS = {"fuse_fp": False, "enable_backward": False, "max_unroll": 1}


def _leg(spec: T3Spec, k: int, P):
    """``(f_k, hx_k, hy_k) = leg(ft, fx, fy, dt, tre, prm)``: the forces down inclined leg k of one parent."""
    real, F = REAL[spec.precision], TF3[spec.precision]
    ex, ey = STARS[spec.lattice].vectors[k]
    parallel = spec.parallel

    @wp.func
    def leg(ft: real, fx: real, fy: real, dt: real, tre: real, prm: P):
        eh = real(0.0)
        if wp.static(ex != 0.0 and ey != 0.0):
            eh = F.along(real(wp.static(ex)), fx, real(wp.static(ey)), fy)
        if wp.static(ex != 0.0 and ey == 0.0):
            eh = F.along_axis(real(wp.static(ex)), fx)
        if wp.static(ex == 0.0):
            eh = F.along_axis(real(wp.static(ey)), fy)
        fk = F.leg_vertical(prm.inv_n, dt, ft, prm.two_r, eh)
        h = real(0.0)
        if wp.static(parallel):
            h = F.leg_parallel(prm.tan_psi, fk)
        else:
            h = F.leg_horizontal(prm.inv_n, prm.two_dh, eh, tre, ft)
        return fk, real(wp.static(ex)) * h, real(wp.static(ey)) * h

    return leg


def _child(spec: T3Spec, P, A4):
    """``(t, x, y) = child(src, cf, b, j, i, body, prm)``: the new (F_t, F_x, F_y) of grain (i, j) of a channel
    ``src`` whose parents' coefficients are in ``cf`` (component 3, when drawn)."""
    real = REAL[spec.precision]
    F = TF3[spec.precision]
    star = STARS[spec.lattice]
    n, W = star.n, spec.width
    legs = [_leg(spec, k, P) for k in range(n)]
    EX = tuple(e[0] != 0.0 for e in star.vectors)
    EY = tuple(e[1] != 0.0 for e in star.vectors)
    FX, FY = EX.index(True), EY.index(True)        # the first leg with an x (y) component starts its sum
    DI = tuple(o[0] for o in star.offsets)
    DJ = tuple(o[1] for o in star.offsets)
    random, periodic = spec.random, spec.periodic

    @wp.func
    def coef(cf: A4, b: int, j: int, i: int, prm: P):
        dt = prm.dt
        tre = prm.two_r_eta
        if wp.static(random == "p"):
            dt = cf[3, b, j, i]
        if wp.static(random == "eta"):
            tre = cf[3, b, j, i]
        return dt, tre

    @wp.func
    def child(src: A4, cf: A4, b: int, j: int, i: int, body: real, prm: P):
        ft = src[0, b, j, i]
        fx = src[1, b, j, i]
        fy = src[2, b, j, i]
        dt, tre = coef(cf, b, j, i, prm)
        # the vertical leg: what the own parent's inclined legs do not carry, summed in increasing k
        st = real(0.0)
        sx = real(0.0)
        sy = real(0.0)
        for k in range(wp.static(n)):
            fk, hx, hy = wp.static(legs[k])(ft, fx, fy, dt, tre, prm)
            if wp.static(k == 0):
                st = fk
            else:
                st = st + fk
            if wp.static(k == FX):
                sx = hx
            if wp.static(EX[k] and k != FX):
                sx = sx + hx
            if wp.static(k == FY):
                sy = hy
            if wp.static(EY[k] and k != FY):
                sy = sy + hy
        nt = body + F.rest(ft, st)
        nx = F.rest(fx, sx)
        ny = F.rest(fy, sy)
        # the inclined legs arriving from the parents at (i - di_k, j - dj_k), in increasing k
        for k in range(wp.static(n)):
            pi = i - wp.static(DI[k])
            pj = j - wp.static(DJ[k])
            inside = int(1)
            if wp.static(periodic):      # |di|, |dj| <= 1: one compare and select per axis, no division
                pi = wp.where(pi < 0, pi + W, wp.where(pi >= W, pi - W, pi))
                pj = wp.where(pj < 0, pj + W, wp.where(pj >= W, pj - W, pj))
            else:
                if pi < 0 or pi >= W or pj < 0 or pj >= W:
                    inside = 0
            if inside == 1:
                pdt, ptre = coef(cf, b, pj, pi, prm)
                fk, hx, hy = wp.static(legs[k])(src[0, b, pj, pi], src[1, b, pj, pi], src[2, b, pj, pi],
                                                pdt, ptre, prm)
                nt = nt + fk
                if wp.static(EX[k]):
                    nx = nx + hx
                if wp.static(EY[k]):
                    ny = ny + hy
        return nt, nx, ny

    return child


@lru_cache(maxsize=32)
def build(spec: T3Spec) -> types.SimpleNamespace:
    """Every kernel of ``spec``, compiled as one Warp module."""
    name = "grainstress_warp_tensorial3d_" + hashlib.sha1(repr(spec).encode()).hexdigest()[:16]
    wp.set_module_options(MODULE_OPTIONS, module=name)
    kernel = wp.kernel(enable_backward=False, module=name)
    return types.SimpleNamespace(spec=spec, module=name, **_state_kernels(spec, kernel), **_reductions(spec, kernel))


def _state_kernels(spec: T3Spec, kernel) -> dict:
    """``top`` and ``step`` (module docstring)."""
    real, W, K = REAL[spec.precision], spec.width, spec.K
    P = PARAMS[spec.precision]
    F = TF3[spec.precision]
    A4 = wp.array4d(dtype=real)
    child = _child(spec, P, A4)
    load1 = philox.layer_loader(1, spec.rng)
    WO, u1 = philox.words_type(1), philox.uniform(spec.precision, 1)
    random, resp, ov, stream = spec.random, spec.response, spec.overload, spec.stream

    @wp.func
    def draw(m: WO, s: int, prm: P):
        """The grain's drawn coefficient from its uniform: d_t = 1 - p_M·u, or 2r·c0²(1 + σ√3(2u - 1))."""
        u = u1(m, 0, s)
        v = real(0.0)
        if wp.static(random == "p"):
            v = F.three_leg_spread(F.p_uniform(u, prm.p_max))
        if wp.static(random == "eta"):
            v = F.two_r_times(prm.two_r, F.eta_uniform(u, prm.c0sq, prm.eta_amp))
        return v

    @kernel
    def top(f: A4, g: A4, r0: int, drawn: int, prm: P):
        b, j, c = wp.tid()
        r = wp.uint32(r0 + b)
        mo = WO()
        if wp.static(ov == "random"):
            mo = load1(prm.seed, r, c, 0, j, STREAM_OVERLOAD)
        mc = WO()
        if wp.static(random != ""):
            if drawn != 0:
                mc = load1(prm.seed, r, c, 0, j, wp.static(stream))
        for s in range(wp.static(K)):
            i = c * K + s
            if i < W:
                v = prm.wg
                if wp.static(ov == "uniform"):
                    v = v + prm.ov_add
                if wp.static(ov == "random"):
                    v = v + (prm.ov_add + prm.ov_amp * (real(2.0) * u1(mo, 0, s) - real(1.0)))
                f[0, b, j, i] = v
                f[1, b, j, i] = real(0.0)
                f[2, b, j, i] = real(0.0)
                if wp.static(random != ""):
                    if drawn != 0:
                        f[3, b, j, i] = draw(mc, s, prm)
                if wp.static(resp):
                    gv = real(0.0)
                    if i == prm.src_i and j == prm.src_j:
                        gv = real(1.0)
                    g[0, b, j, i] = gv
                    g[1, b, j, i] = real(0.0)
                    g[2, b, j, i] = real(0.0)

    @kernel
    def step(fs: A4, fd: A4, gs: A4, gd: A4, t: int, r0: int, drawn: int, prm: P):
        b, j, c = wp.tid()
        mc = WO()
        if wp.static(random != ""):
            if drawn != 0:
                mc = load1(prm.seed, wp.uint32(r0 + b), c, t + 1, j, wp.static(stream))
        for s in range(wp.static(K)):
            i = c * K + s
            if i < W:
                nt, nx, ny = child(fs, fs, b, j, i, prm.wg, prm)
                fd[0, b, j, i] = nt
                fd[1, b, j, i] = nx
                fd[2, b, j, i] = ny
                if wp.static(random != ""):
                    if drawn != 0:
                        fd[3, b, j, i] = draw(mc, s, prm)
                if wp.static(resp):
                    gt, gx, gy = child(gs, fs, b, j, i, real(0.0), prm)
                    gd[0, b, j, i] = gt
                    gd[1, b, j, i] = gx
                    gd[2, b, j, i] = gy

    return {"top": top, "step": step}


def _reductions(spec: T3Spec, kernel) -> dict:
    """``lines``, ``fold`` and ``hist`` (module docstring), in float64."""
    real, W = REAL[spec.precision], spec.width
    O = TF3["float64"]
    A4 = wp.array4d(dtype=real)
    F2 = wp.array2d(dtype=wp.float64)
    F3 = wp.array3d(dtype=wp.float64)
    I3 = wp.array3d(dtype=wp.int32)

    @kernel
    def lines(f: A4, mode: int, mean: F2, X: F2, Y: F2, R2: F2, out: F3):
        b, j = wp.tid()
        s0 = wp.float64(0.0)
        s1 = wp.float64(0.0)
        s2 = wp.float64(0.0)
        for i in range(W):
            a = wp.float64(f[0, b, j, i])
            if mode == 2:
                s0 = s0 + a * X[j, i]
                s1 = s1 + a * Y[j, i]
                s2 = s2 + a * R2[j, i]
            else:
                x = wp.float64(f[1, b, j, i])
                y = wp.float64(f[2, b, j, i])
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

    @kernel
    def fold(lin: F3, count: wp.float64, row: int, out: F3, mean: F2):
        c, b = wp.tid()
        s = wp.float64(0.0)
        for j in range(W):
            s = s + lin[c, b, j]
        out[row, b, c] = s / count
        mean[c, b] = s / count

    @kernel
    def hist(f: A4, nominal: wp.float64, bpu: wp.float64, bins: int, hd: int, counts: I3):
        b, j = wp.tid()
        for i in range(W):
            u = wp.float64(f[0, b, j, i]) / nominal
            k = O.hist_bin(u, bpu, bins) + 1
            wp.atomic_add(counts, hd, b, k, 1)

    return {"lines": lines, "fold": fold, "hist": hist}
