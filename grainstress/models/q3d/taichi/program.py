"""The compiled Taichi kernels of the 2+1-D q-model for one plan (cached with the seed cleared).

One row per launch sequence, parallel over grains of the whole batch:

* ``top`` (batch, line, x block): row 0, w = w_g + overload (the random one from STREAM_OVERLOAD,
  draw 0, line j), g = δ at the source;
* ``emit`` (batch, line, x block): the q's of the K parents of a Philox block, computed once per
  parent from one call per draw (:func:`grainstress.backends.taichi.layer_draws.make_layer_draws`),
  and their leg amounts T[b, channel, k, j, i] (the last leg takes the remainder);
* ``gather`` (batch, line, column): child (i, j) = w_g + Σ_k T_k of its parent (i - dx_k, j - dy_k)
  in increasing k (parents beyond open sides send nothing), written to the other parity;
* ``observe`` (batch, line): one thread sums a line in increasing i: the profile's shifted sums, the
  centroid's Σ g·x, Σ g·y (per realisation, row and line: PR), the histogram (an integer atomic per
  bin, and the line's shifted sums of u - 1: PH) and the response rows at the response depths (RS);
* ``lags`` (batch, lag, line): the correlation sums of one line (PC), as
  :func:`grainstress.backends.warp.layers.lag_kernel` does.

The arithmetic of every grain is the NumPy reference's (:mod:`grainstress.models.q3d.numpy`), so
the state is the same bits in float64; the host sums the per-line partials in a fixed order.
"""

import dataclasses
import types
from functools import lru_cache

import numpy as np
import taichi as ti

from grainstress.backends.taichi.layer_draws import make_layer_draws
from grainstress.backends.taichi.prims import namespace, physics, real_type
from grainstress.formulae import lattice3d, observe
from grainstress.formulae.bind import bind_modules
from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.q3d.plan import STREAM_Q, Q3Plan
from grainstress.models.qfamily.taichi import make_fractions

_L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})


@lru_cache(maxsize=None)
def _observers():
    """observe and lattice3d formulae as ``ti.func`` in float64."""
    return bind_modules([observe, lattice3d], namespace("float64"), wrap=ti.func)


def program(plan: Q3Plan) -> types.SimpleNamespace:
    return _build(dataclasses.replace(plan, seed=0))


@lru_cache(maxsize=16)
def _build(plan: Q3Plan) -> types.SimpleNamespace:
    p = plan
    F, O = physics(str(p.precision)), _observers()
    real = real_type(str(p.precision))
    W, N, K, D = p.width, p.legs, p.precision.columns_per_call, p.family.draws
    NBLK = W // K + (1 if W % K else 0)
    code, periodic, CH = lattice3d.LATTICE_CODES[p.lattice], p.periodic, 2 if p.response else 1
    ov = p.overload
    B0, A0s3, ov_mean = (ov.added if ov.kind == "uniform" else 0.0), ov.amplitude, (ov.mean if ov.random else 0.0)
    src, srcy = p.response_source, p.response_source_y
    q_draws = make_layer_draws(str(p.precision), D, STREAM_Q, p.rng)
    ov_draws = make_layer_draws(str(p.precision), 1 if ov.random else 0, STREAM_OVERLOAD, p.rng)
    fractions = make_fractions(p.family, str(p.precision))
    classes = [[(int(_L.leg_offset_x(k, code, c)), int(_L.leg_offset_y(k, code, c))) for k in range(N)]
               for c in range(lattice3d.ROW_PERIOD[p.lattice])]
    nd = ti.types.ndarray()

    @ti.kernel
    def top(S: nd, nb: ti.i32, r0: ti.i64, seed: ti.u32):
        for b, j, c in ti.ndrange(nb, W, NBLK):
            u = ov_draws(seed, r0 + b, 0, j, c)
            for ln in ti.static(range(K)):
                i = c * K + ln
                if i < W:
                    w = real(p.grain_weight)
                    if ti.static(ov.kind == "uniform"):
                        w = w + real(B0)
                    if ti.static(ov.random):
                        w = w + (real(ov_mean) + real(A0s3) * (real(2.0) * u[ln, 0] - real(1.0)))
                    S[b, 0, 0, j, i] = w
                    if ti.static(CH == 2):
                        S[b, 1, 0, j, i] = ti.select(i == src and j == srcy, real(1.0), real(0.0))

    @ti.kernel
    def emit(S: nd, T: nd, nb: ti.i32, r0: ti.i64, seed: ti.u32, t: ti.i32, par: ti.i32):
        for b, j, c in ti.ndrange(nb, W, NBLK):
            u = q_draws(seed, r0 + b, t, j, c)
            for ln in ti.static(range(K)):
                i = c * K + ln
                if i < W:
                    q = fractions(ti.Vector([u[ln, d] for d in ti.static(range(u.m))]))
                    for ch in ti.static(range(CH)):
                        w = S[b, ch, par, j, i]
                        emitted = F.leg_amount(q[0], w)        # Σ_k T_k in increasing k, as the reference
                        T[b, ch, 0, j, i] = emitted
                        for k in ti.static(range(1, N - 1)):
                            a = F.leg_amount(q[k], w)
                            T[b, ch, k, j, i] = a
                            emitted = emitted + a
                        T[b, ch, N - 1, j, i] = F.last_leg_amount(w, emitted)

    def gather_for(offs):
        @ti.kernel
        def gather(S: nd, T: nd, nb: ti.i32, par: ti.i32):
            for b, j, i in ti.ndrange(nb, W, W):
                for ch in ti.static(range(CH)):
                    v = real(p.grain_weight) if ti.static(ch == 0) else real(0.0)
                    for k in ti.static(range(N)):
                        ip = i - offs[k][0]
                        jp = j - offs[k][1]
                        if ti.static(periodic):
                            v = v + T[b, ch, k, (jp + W) % W, (ip + W) % W]
                        else:
                            if 0 <= ip < W and 0 <= jp < W:
                                v = v + T[b, ch, k, jp, ip]
                    S[b, ch, 1 - par, j, i] = v
        return gather

    gathers = [gather_for(o) for o in classes]
    return types.SimpleNamespace(top=top, emit=emit, gathers=gathers, observe=_observe(p, O, real),
                                 lags=_lags(p, real) if p.corr_depths else None)


def _observe(p: Q3Plan, O, real):
    """``observe(S, PR, PH, HC, RS, nb, par, t, mu, s1, hd, rd, bpu)``: one thread per (realisation, line)."""
    W, code, periodic = p.width, lattice3d.LATTICE_CODES[p.lattice], p.periodic
    prof, resp, hist = p.profile, p.response, bool(p.hist_depths)
    src, srcy, bins = p.response_source, p.response_source_y, p.hist_bins
    nd = ti.types.ndarray()

    @ti.kernel
    def obs(S: nd, PR: nd, PH: nd, HC: nd, RS: nd, nb: ti.i32, par: ti.i32, t: ti.i32, mu: ti.f64, s1: ti.f64,
            hd: ti.i32, rd: ti.i32, bpu: ti.f64):
        for b, j in ti.ndrange(nb, W):
            s_1 = ti.f64(0.0)
            s_2 = ti.f64(0.0)
            cx = ti.f64(0.0)
            cy = ti.f64(0.0)
            h1 = ti.f64(0.0)
            h2 = ti.f64(0.0)
            cj = O.centred_x(j, s1, srcy, W, periodic)
            for i in range(W):
                w64 = ti.cast(S[b, 0, par, j, i], ti.f64)
                if ti.static(prof):
                    dlt = w64 - mu
                    s_1 += dlt
                    s_2 += dlt * dlt
                if ti.static(hist):
                    if hd >= 0:
                        u = w64 / mu
                        k = O.hist_bin(u, bpu, bins)
                        ti.atomic_add(HC[b // 32, hd, k + 1], 1)
                        du = u - ti.f64(1.0)
                        h1 += du
                        h2 += du * du
                if ti.static(resp):
                    g64 = ti.cast(S[b, 1, par, j, i], ti.f64)
                    ci = O.centred_x(i, s1, src, W, periodic)
                    cx += g64 * O.physical_x(ci, cj, code)
                    cy += g64 * O.physical_y(ci, cj, code)
                    if rd >= 0:
                        RS[b, rd, j, i] = g64
            PR[b, t, 0, j] = s_1
            PR[b, t, 1, j] = s_2
            PR[b, t, 2, j] = cx
            PR[b, t, 3, j] = cy
            if ti.static(hist):
                if hd >= 0:
                    PH[b, hd, 0, j] = h1
                    PH[b, hd, 1, j] = h2

    return obs


def _lags(p: Q3Plan, real):
    W, periodic = p.width, p.periodic
    nd = ti.types.ndarray()

    @ti.kernel
    def lags(S: nd, PC: nd, di: nd, dj: nd, nb: ti.i32, nlag: ti.i32, par: ti.i32, mu: ti.f64, cd: ti.i32):
        for b, n, j in ti.ndrange(nb, nlag + 1, W):
            a = ti.f64(0.0)
            if n < nlag:
                dx = di[n]
                j2 = j + dj[n]
                if ti.static(periodic):
                    j2 = (j2 % W + W) % W
                    for i in range(W):
                        i2 = ((i + dx) % W + W) % W
                        a += (ti.cast(S[b, 0, par, j, i], ti.f64) - mu) * (ti.cast(S[b, 0, par, j2, i2], ti.f64) - mu)
                else:
                    if 0 <= j2 < W:
                        for i in range(ti.max(0, -dx), ti.min(W, W - dx)):
                            a += (ti.cast(S[b, 0, par, j, i], ti.f64) - mu) * \
                                (ti.cast(S[b, 0, par, j2, i + dx], ti.f64) - mu)
            else:
                for i in range(W):
                    a += ti.cast(S[b, 0, par, j, i], ti.f64) - mu
            PC[cd, n, b, j] = a

    return lags
