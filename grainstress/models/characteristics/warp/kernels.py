"""Warp kernels of the characteristics network, specialised on (precision, random, response, overload, pile).

Layout: every per-point array is (width, batch), indexed [i, b], and every
per-point kernel is launched over dim (width, batch) (or (blocks, batch)),
so that consecutive threads touch consecutive realisations (coalesced on
CUDA).  Per-realisation kernels run over dim (batch,) and loop over the
points in increasing i.

* ``top``     (W, B): generation 0 (in a pile, w_g only on the points inside it: :func:`grain`);
* ``speeds``  (blocks, B): one Philox call per block of K points, K speeds
  (only compiled when Δ > 0);
* ``step``    (W, B): child i from parents i and i+1: its place and the two
  force vectors that reach it (gather form: each child reads its two parents,
  nothing is scattered, so there is no race and no atomic); in a pile the
  child's body is w_g only if its own place lies inside the pile (float64
  geometry, the NumPy reference's ``pile_inside``);
* ``cells`` (W, B) and ``window`` (B,): d = floor ξ and f of every point,
  then the range [d_min, d_max] of each realisation (a sequential loop:
  deterministic, no atomics);
* ``deposit`` (W, B): the restart's cloud-in-cell deposit in *gather* form.
  A deposit is a scatter (point i adds to sites i + d and i + d + 1); done
  with float atomics its sums would depend on thread order, so instead site j
  scans the points i' = j - 1 - d_max ... j - d_min of its realisation in
  increasing order and adds the part each deposits on it.  The window holds
  every contributor, each point's parts go to exactly one site each (the
  membership test uses the same d as the scan), and the order is that of the
  NumPy reference, so the sums are the same bits;
* the restart's other readings (``restart`` = (rule, reset F_x, by depth),
  ``CPlan.restart_spec``; compiled only when the scene asks for one:
  :func:`_restart_variants`): ``due`` (B,) decides per realisation whether it
  restarts now and with which phase and depth, ``cells_v`` the offsets r of
  the points from their new sites, ``deposit_v`` the conservative deposits in
  the gather form above, ``nearest_v`` the ``nearest`` reading (site j scans
  its window and keeps the nearest old point on each side);
* ``observe`` (B,): per-realisation statistics of one generation: sums and
  centred second moments of F_t, F_x and depth, arching fraction, centroid,
  histogram counts, binned response and pressure (points in increasing i,
  as the NumPy reference's ``bincount``).

Floating-point contraction (FMA) is off, as in the q-model's Warp kernels,
so the arithmetic is the reference's operation by operation; what differs is
``tan`` (C library vs NumPy, a few ulp) and the order of the statistics sums.
"""

import hashlib
import types
import typing
from functools import lru_cache

import warp as wp

from grainstress.models.characteristics import formulae as chf
from grainstress.formulae import observe, philox, pile, uniform
from grainstress.formulae.bind import bind_modules
from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.models.characteristics.plan import STREAM_OVERLOAD, STREAM_SPEED

from grainstress.backends.warp.prims import REAL, _floor_int, _select, lo32  # shared with the q-model kernels

MODULE_OPTIONS = {"fuse_fp": False, "enable_backward": False, "max_unroll": 1}
ROW_SLOTS = ("ft_s", "ft_m2", "fx_s", "fx_m2", "t_s", "t_m2", "arch", "cx")
UNROLL = 8      # points per step of the per-realisation loops (:func:`_chains`): loads in flight per thread


def _namespace(precision: str) -> dict:
    return {"u32": wp.uint32, "u64": wp.uint64, "lo32": lo32, "real": REAL[precision], "log": wp.log, "exp": wp.exp,
            "tan": wp.tan, "floor": wp.floor, "select": _select, "minimum": wp.min, "maximum": wp.max,
            "floor_int": _floor_int, "absolute": wp.abs,
            **{n: wp.uint32(getattr(philox, n)) for n in ("PHILOX_M0", "PHILOX_M1", "PHILOX_W0", "PHILOX_W1")}}


def _wrapper(tag: str):
    # one Warp module per binding (the Warp q-model binds the same formulae under its own tags)
    def wrap(f):
        f.__module__ = f"{f.__module__}.warp_characteristics_{tag}"
        return wp.func(f)
    return wrap


F = {p: bind_modules([philox, uniform, chf, observe, pile], _namespace(p), wrap=_wrapper(p), annotate=typing.Any)
     for p in REAL}


def _types(precision: str):
    """(real, Fp, O, f64): the state type, the formulae in it and in float64 (geometry, statistics)."""
    return REAL[precision], F[precision], F["float64"], wp.float64


@lru_cache(maxsize=16)
def build(precision: str, random: bool, response: bool, overload: str, pile: bool = False,
          restart: tuple | None = None) -> types.SimpleNamespace:
    """The kernels of one specialisation, compiled together as one Warp module.

    ``pile``: the sandpile body is compiled in; its numbers (``pile_c``, cap, axis) are arguments.
    ``restart``: ``CPlan.restart_spec``, None for the plain restart (nothing more compiled).
    """
    key = (precision, random, response, overload, pile) + ((restart,) if restart is not None else ())
    name = "grainstress_warp_characteristics_" + hashlib.sha1(repr(key).encode()).hexdigest()[:16]
    wp.set_module_options(MODULE_OPTIONS, module=name)
    kernel = wp.kernel(enable_backward=False, module=name)
    u_of = _uniform(precision)
    grain = _grain(precision)
    top, speeds = _top_and_speeds(kernel, precision, response, overload, pile, u_of, grain)
    step = _step(kernel, precision, random, response, pile, grain)
    cells, window, deposit = _restart(kernel, precision, response)
    observe = _observe(kernel, precision, response)
    variants = _restart_variants(kernel, precision, response, restart) if restart is not None else {}
    return types.SimpleNamespace(module=name, top=top, speeds=speeds, step=step, cells=cells, window=window,
                                 deposit=deposit, observe=observe, K=COLUMNS_PER_CALL[precision], **variants)


def _uniform(precision: str):
    """``u_of(w0, w1, w2, w3, s)``: uniform s of one Philox call (the word allocation of formulae.uniform)."""
    Fp = F[precision]
    if precision == "float32":
        @wp.func
        def u_of(w0: wp.uint32, w1: wp.uint32, w2: wp.uint32, w3: wp.uint32, s: int):
            w = w0
            if s == 1:
                w = w1
            if s == 2:
                w = w2
            if s == 3:
                w = w3
            return Fp.u01_f32(w)
    else:
        @wp.func
        def u_of(w0: wp.uint32, w1: wp.uint32, w2: wp.uint32, w3: wp.uint32, s: int):
            u = Fp.u01_f64(w0, w1)
            if s == 1:
                u = Fp.u01_f64(w2, w3)
            return u
    return u_of


def _grain(precision: str):
    """``grain(...)``: the sandpile body of one point (w_g inside the pile, else 0)."""
    real, Fp, O, f64 = _types(precision)

    @wp.func
    def grain(i: int, xi: real, eta: real, wg: real, n: int, half: int, h: f64, W: int, tau0: f64,
              pc: f64, cap: f64, centre: f64):
        # w_g if point i of generation n at offsets (ξ, η) lies inside the pile, else 0 (reference pile_inside)
        x = O.centred_x(f64((i + half) % W) + f64(xi), h, centre, W, 1)
        t = O.generation_depth(n, f64(eta), tau0)
        return Fp.pile_body(O.inside_pile(x, pc, t, cap), wg)

    return grain


def _top_and_speeds(kernel, precision: str, response: bool, overload: str, pile: bool, u_of, grain):
    """``top`` (generation 0, with the overload and the response source) and ``speeds`` (the random c)."""
    real, Fp, O, f64 = _types(precision)
    K = COLUMNS_PER_CALL[precision]
    A = wp.array2d(dtype=real)

    @kernel
    def top(xi: A, eta: A, fx: A, ft: A, gx: A, gt: A, seed: wp.uint32, r0: int, wg: real, ov_add: real,
            ov_amp: real, ov_col: int, source: int, W: int, tau0: f64, pc: f64, cap: f64, centre: f64):
        i, b = wp.tid()
        v = wg
        if wp.static(pile):
            v = grain(i, real(0.0), real(0.0), wg, 0, 0, f64(0.0), W, tau0, pc, cap, centre)
        if wp.static(overload == "uniform"):
            v = v + ov_add
        if wp.static(overload == "random"):
            w0, w1, w2, w3 = Fp.philox4x32_10(wp.uint32(i // K), wp.uint32(0), wp.uint32(0),
                                              wp.uint32(STREAM_OVERLOAD), seed, wp.uint32(r0 + b))
            u = u_of(w0, w1, w2, w3, i % K)
            v = v + (ov_add + ov_amp * (real(2.0) * u - real(1.0)))
        if wp.static(overload == "point"):
            if i == ov_col:
                v = v + ov_add
        xi[i, b] = real(0.0)
        eta[i, b] = real(0.0)
        fx[i, b] = real(0.0)
        ft[i, b] = v
        if wp.static(response):
            gx[i, b] = real(0.0)
            gt[i, b] = wp.where(i == source, real(1.0), real(0.0))

    @kernel
    def speeds(c: A, seed: wp.uint32, r0: int, n: int, c0: real, delta: real, W: int):
        blk, b = wp.tid()
        w0, w1, w2, w3 = Fp.philox4x32_10(wp.uint32(blk), wp.uint32(n), wp.uint32(0), wp.uint32(STREAM_SPEED),
                                          seed, wp.uint32(r0 + b))
        for s in range(wp.static(K)):
            i = blk * K + s
            if i < W:
                c[i, b] = Fp.speed(u_of(w0, w1, w2, w3, s), c0, delta)

    return top, speeds


def _step(kernel, precision: str, random: bool, response: bool, pile: bool, grain):
    """``step``: the children of one generation from their two parents (gather form)."""
    real, Fp, O, f64 = _types(precision)
    A = wp.array2d(dtype=real)
    I2 = wp.array2d(dtype=wp.int32)

    @wp.func
    def emit(fx_l: real, ft_l: real, c_l: real, fx_r: real, ft_r: real, c_r: real, body: real):
        # right-going leg of the left parent + left-going leg of the right parent (formulae order)
        tr = Fp.emit_t_right(ft_l, fx_l, c_l)
        xr = Fp.emit_x_right(c_l, tr)
        tr_r = Fp.emit_t_right(ft_r, fx_r, c_r)
        tl = Fp.emit_rest(ft_r, tr_r)
        xl = Fp.emit_rest(fx_r, Fp.emit_x_right(c_r, tr_r))
        return Fp.gather(real(0.0), xr, xl), Fp.gather(body, tr, tl)

    @kernel
    def step(xi: A, eta: A, fx: A, ft: A, gx: A, gt: A, c: A,
             xi2: A, eta2: A, fx2: A, ft2: A, gx2: A, gt2: A, arch: I2,
             c0: real, tau0: real, wg: real, W: int,
             gen: int, half: int, h: f64, tau0_64: f64, pc: f64, cap: f64, centre: f64):
        # gen, half = ⌊gen/2⌋ mod W, h = (gen mod 2)/2: the children's generation (pile body only)
        i, b = wp.tid()
        r = (i + 1) % W
        c_l = c0
        c_r = c0
        if wp.static(random):
            c_l = c[i, b]
            c_r = c[r, b]
        xl, xr, el, er = xi[i, b], xi[r, b], eta[i, b], eta[r, b]
        s = Fp.crossing(xl, xr, el, er, c_l, c_r)
        a = Fp.arches(s, el, er)
        xc = Fp.child_xi(xl, xr, el, er, c_l, s, a)
        ec = Fp.child_eta(el, er, s, tau0, a)
        xi2[i, b] = xc
        eta2[i, b] = ec
        arch[i, b] = wp.where(a, 1, 0)
        body = wg
        if wp.static(pile):
            body = grain(i, xc, ec, wg, gen, half, h, W, tau0_64, pc, cap, centre)
        nx, nt = emit(fx[i, b], ft[i, b], c_l, fx[r, b], ft[r, b], c_r, body)
        fx2[i, b] = nx
        ft2[i, b] = nt
        if wp.static(response):
            mx, mt = emit(gx[i, b], gt[i, b], c_l, gx[r, b], gt[r, b], c_r, real(0.0))
            gx2[i, b] = mx
            gt2[i, b] = mt

    return step


def _cic_gather(precision: str, response: bool, ngp: bool = False):
    """``gather``: the forces that the cloud-in-cell deposit (or, ``ngp``, the nearest-site deposit) brings
    to new site j of realisation b, scanning the old points i = j - 1 - hi ... (the window ``lohi``).
    Returns (F_x, F_t, g_x, g_t) in the order the reference sums them."""
    real, Fp, O, f64 = _types(precision)
    A = wp.array2d(dtype=real)
    I2 = wp.array2d(dtype=wp.int32)

    @wp.func
    def part(v: real, f: real, right: bool):
        rp = Fp.deposit_right(f, v)
        return wp.where(right, rp, Fp.emit_rest(v, rp))

    def gather(j: int, b: int, d: I2, f: A, lohi: I2, fx: A, ft: A, gx: A, gt: A, W: int):
        lo = lohi[b, 0]
        hi = lohi[b, 1]
        ax = real(0.0)
        at = real(0.0)
        bx = real(0.0)
        bt = real(0.0)
        for o in range(wp.min(hi - lo + 2, W)):
            i = Fp.wrap(j - 1 - hi + o, W)
            di = d[i, b]
            as_left = Fp.wrap(i + di, W) == j
            as_right = Fp.wrap(i + di + 1, W) == j
            if wp.static(ngp):                       # the whole force to the nearest site, no right part
                if as_left:
                    ax = ax + fx[i, b]
                    at = at + ft[i, b]
                    if wp.static(response):
                        bx = bx + gx[i, b]
                        bt = bt + gt[i, b]
            else:
                if as_left or as_right:
                    fi = f[i, b]
                    ax = ax + part(fx[i, b], fi, as_right)
                    at = at + part(ft[i, b], fi, as_right)
                    if wp.static(response):
                        bx = bx + part(gx[i, b], fi, as_right)
                        bt = bt + part(gt[i, b], fi, as_right)
        return ax, at, bx, bt

    # Warp keys a function by its qualified name: the two deposits must not share one within a module
    gather.__qualname__ = gather.__name__ = "gather_ngp" if ngp else "gather_cic"
    return wp.func(gather)


def _restart(kernel, precision: str, response: bool):
    """``cells``, ``window`` and ``deposit``: the restart's cloud-in-cell deposit in gather form."""
    real, Fp, O, f64 = _types(precision)
    A = wp.array2d(dtype=real)
    I2 = wp.array2d(dtype=wp.int32)
    gather = _cic_gather(precision, response)

    @kernel
    def cells(xi: A, d: I2, f: A):
        i, b = wp.tid()
        di = Fp.cell_offset(xi[i, b])
        d[i, b] = di
        f[i, b] = Fp.cell_fraction(xi[i, b], di)

    R = _chains(precision)

    @kernel
    def window(d: I2, lohi: I2, W: int):
        b = wp.tid()
        lo, hi = R.window(d, b, W)
        lohi[b, 0] = lo
        lohi[b, 1] = hi

    @kernel
    def deposit(d: I2, f: A, lohi: I2, fx: A, ft: A, gx: A, gt: A,
                xi2: A, eta2: A, fx2: A, ft2: A, gx2: A, gt2: A, W: int):
        j, b = wp.tid()
        ax, at, bx, bt = gather(j, b, d, f, lohi, fx, ft, gx, gt, W)
        xi2[j, b] = real(0.0)
        eta2[j, b] = real(0.0)
        fx2[j, b] = ax
        ft2[j, b] = at
        if wp.static(response):
            gx2[j, b] = bx
            gt2[j, b] = bt

    return cells, window, deposit


def _restart_variants(kernel, precision: str, response: bool, spec: tuple) -> dict:
    """``due``, ``cells_v``, ``deposit_v`` and ``nearest_v``: the restart under the reading ``spec`` = (rule,
    reset F_x, by depth), in the reference's arithmetic (``CKernel.restart_variant``)."""
    return {**_restart_schedule(kernel, precision, spec), **_restart_gathers(kernel, precision, response, spec)}


def _restart_arrays(real):
    """The array types of the restart readings' kernels: (state, cells, per-realisation int and real)."""
    return wp.array2d(dtype=real), wp.array2d(dtype=wp.int32), wp.array(dtype=wp.int32), wp.array(dtype=real)


def _restart_schedule(kernel, precision: str, spec: tuple) -> dict:
    """``due`` (per realisation: restart now, the new lattice's phase and η) and ``cells_v`` (the cell of
    every old point on the new lattice) under the reading ``spec``."""
    real, Fp, O, f64 = _types(precision)
    A, I2, I1, R1 = _restart_arrays(real)
    rule, reset, by_depth = spec
    staggered, ngp = rule == "cic_staggered", rule == "nearest_conservative"
    R = _chains(precision)

    @kernel
    def due(eta: A, k: I1, go: I1, phase: R1, eta_new: R1, W: int, n: int, tau0: f64, t_d: f64):
        # per realisation: restart now (go), the new lattice's phase and η, and the count of restarts k
        b = wp.tid()
        g = int(1)
        e = real(0.0)
        if wp.static(by_depth):
            s = R.total(eta, b, W, f64(0.0))
            g = wp.where(O.depth_due(O.mean_depth(n, s, W, tau0), k[b], t_d), 1, 0)
            e = real(s / f64(W))
        ph = real(0.0)
        if wp.static(staggered):
            ph = Fp.staggered_phase(k[b] + 1)
        go[b] = g
        phase[b] = ph
        eta_new[b] = e
        k[b] = k[b] + g

    @kernel
    def cells_v(xi: A, phase: R1, d: I2, f: A):
        # d and f of the deposit (nearest: d = floor r, and r itself in f)
        i, b = wp.tid()
        r = xi[i, b]
        if wp.static(staggered):
            r = Fp.site_offset(r, phase[b])
        if wp.static(ngp):
            d[i, b] = Fp.nearest_cell(r)
            f[i, b] = real(0.0)
        elif wp.static(rule == "nearest"):
            d[i, b] = Fp.cell_offset(r)
            f[i, b] = r
        else:
            di = Fp.cell_offset(r)
            d[i, b] = di
            f[i, b] = Fp.cell_fraction(r, di)

    return {"due": due, "cells_v": cells_v}


def _restart_gathers(kernel, precision: str, response: bool, spec: tuple) -> dict:
    """``deposit_v`` (cloud-in-cell or nearest-site deposit) and ``nearest_v`` (the mean of the nearest old
    point on each side) under the reading ``spec``; a realisation not due keeps its generation."""
    real, Fp, O, f64 = _types(precision)
    A, I2, I1, R1 = _restart_arrays(real)
    rule, reset, by_depth = spec
    gather = _cic_gather(precision, response, ngp=rule == "nearest_conservative")

    @wp.func
    def keep(j: int, b: int, xi: A, eta: A, fx: A, ft: A, gx: A, gt: A,
             xi2: A, eta2: A, fx2: A, ft2: A, gx2: A, gt2: A):
        # a realisation that does not restart now keeps its generation
        xi2[j, b] = xi[j, b]
        eta2[j, b] = eta[j, b]
        fx2[j, b] = fx[j, b]
        ft2[j, b] = ft[j, b]
        if wp.static(response):
            gx2[j, b] = gx[j, b]
            gt2[j, b] = gt[j, b]

    @wp.func
    def lay(j: int, b: int, ph: real, e: real, ax: real, at: real, bx: real, bt: real,
            xi2: A, eta2: A, fx2: A, ft2: A, gx2: A, gt2: A):
        # the new point j: at ξ = φ, η = e, with the re-laid forces (F_x = 0 under reset)
        xi2[j, b] = ph
        eta2[j, b] = e
        ft2[j, b] = at
        if wp.static(reset):
            fx2[j, b] = real(0.0)
        else:
            fx2[j, b] = ax
        if wp.static(response):
            gt2[j, b] = bt
            if wp.static(reset):
                gx2[j, b] = real(0.0)
            else:
                gx2[j, b] = bx

    @kernel
    def deposit_v(d: I2, f: A, lohi: I2, go: I1, phase: R1, eta_new: R1, xi: A, eta: A, fx: A, ft: A, gx: A,
                  gt: A, xi2: A, eta2: A, fx2: A, ft2: A, gx2: A, gt2: A, W: int):
        j, b = wp.tid()
        if go[b] == 0:
            keep(j, b, xi, eta, fx, ft, gx, gt, xi2, eta2, fx2, ft2, gx2, gt2)
        else:
            ax, at, bx, bt = gather(j, b, d, f, lohi, fx, ft, gx, gt, W)
            lay(j, b, phase[b], eta_new[b], ax, at, bx, bt, xi2, eta2, fx2, ft2, gx2, gt2)

    @kernel
    def nearest_v(d: I2, r: A, lohi: I2, go: I1, phase: R1, eta_new: R1, xi: A, eta: A, fx: A, ft: A, gx: A,
                  gt: A, xi2: A, eta2: A, fx2: A, ft2: A, gx2: A, gt2: A, W: int):
        # site j: the nearest old point on each side (largest r < 0, smallest r > 0; the first on a tie), or
        # the first at r = 0, scanning i = j - 1 - hi ... j + 1 - lo (unwrapped, increasing)
        j, b = wp.tid()
        if go[b] == 0:
            keep(j, b, xi, eta, fx, ft, gx, gt, xi2, eta2, fx2, ft2, gx2, gt2)
        else:
            lo = lohi[b, 0]
            hi = lohi[b, 1]
            il = int(-1)
            ir = int(-1)
            ie = int(-1)
            rl = real(0.0)
            rr = real(0.0)
            for o in range(hi - lo + 3):
                i = Fp.wrap(j - 1 - hi + o, W)
                ri = Fp.relative_position(o - 1 - hi, r[i, b])
                if ri < real(0.0) and (il < 0 or ri > rl):
                    il = i
                    rl = ri
                if ri > real(0.0) and (ir < 0 or ri < rr):
                    ir = i
                    rr = ri
                if ri == real(0.0) and ie < 0:
                    ie = i
            ax = real(0.0)
            at = real(0.0)
            bx = real(0.0)
            bt = real(0.0)
            if ie >= 0:
                ax = fx[ie, b]
                at = ft[ie, b]
                if wp.static(response):
                    bx = gx[ie, b]
                    bt = gt[ie, b]
            else:
                ax = Fp.nearest_mean(fx[il, b], fx[ir, b])
                at = Fp.nearest_mean(ft[il, b], ft[ir, b])
                if wp.static(response):
                    bx = Fp.nearest_mean(gx[il, b], gx[ir, b])
                    bt = Fp.nearest_mean(gt[il, b], gt[ir, b])
            lay(j, b, phase[b], eta_new[b], ax, at, bx, bt, xi2, eta2, fx2, ft2, gx2, gt2)

    return {"deposit_v": deposit_v, "nearest_v": nearest_v}


@lru_cache(maxsize=None)
def _chains(precision: str) -> types.SimpleNamespace:
    """Per-realisation loops over the W points of realisation b (one thread per realisation), in
    increasing i: sums, centred squares, and the min/max of the cell offsets.  Each takes the points in
    runs of UNROLL, adding them in the loop's own order, so the bits are those of the plain loop; a run's
    loads do not wait on the sum, so they are in flight together (a plain loop left the thread waiting on
    memory once per point).  ``shift`` is added to every point first (the generation's depth for η, else 0:
    0 + x is x for every x but -0, which changes no sum (s starts at +0 and, rounding to nearest, is never
    -0) and no square (e·e drops the sign), so the plain sums keep their bits)."""
    real, f64 = REAL[precision], wp.float64
    A = wp.array2d(dtype=real)

    @wp.func
    def total(v: A, b: int, W: int, shift: f64):
        s = f64(0.0)
        tail = W - W % UNROLL
        i = int(0)
        while i < tail:
            for k in range(wp.static(UNROLL)):
                s = s + (shift + f64(v[i + k, b]))
            i = i + UNROLL
        for j in range(tail, W):
            s = s + (shift + f64(v[j, b]))
        return s

    @wp.func
    def squares(v: A, b: int, W: int, shift: f64, m: f64):
        q = f64(0.0)
        tail = W - W % UNROLL
        i = int(0)
        while i < tail:
            for k in range(wp.static(UNROLL)):
                e = (shift + f64(v[i + k, b])) - m
                q = q + e * e
            i = i + UNROLL
        for j in range(tail, W):
            e = (shift + f64(v[j, b])) - m
            q = q + e * e
        return q

    return types.SimpleNamespace(total=total, squares=squares, window=_cell_window)


@wp.func
def _cell_window(d: wp.array2d(dtype=wp.int32), b: int, W: int):
    """(min, max) of d[0 .. W-1, b] in runs of UNROLL (one precision-free copy for every module)."""
    lo = d[0, b]
    hi = d[0, b]
    tail = W - W % UNROLL
    i = int(0)
    while i < tail:
        for k in range(wp.static(UNROLL)):
            lo = wp.min(lo, d[i + k, b])
            hi = wp.max(hi, d[i + k, b])
        i = i + UNROLL
    for j in range(tail, W):
        lo = wp.min(lo, d[j, b])
        hi = wp.max(hi, d[j, b])
    return lo, hi


def _observe(kernel, precision: str, response: bool):
    """``observe``: the per-realisation statistics of one generation."""
    real, Fp, O, f64 = _types(precision)
    R = _chains(precision)
    A = wp.array2d(dtype=real)
    I2 = wp.array2d(dtype=wp.int32)
    D3 = wp.array3d(dtype=wp.float64)
    C3 = wp.array3d(dtype=wp.int32)

    @wp.func
    def bin_columns(buf: D3, k: int, b: int, xi: A, v: A, half: int, W: int):
        # Σ of v over the points of each column (nearest undisordered position), points in increasing i
        for j in range(W):
            buf[k, j, b] = f64(0.0)
        for i in range(W):
            j = O.nearest_column(i, half, f64(xi[i, b]), W)
            buf[k, j, b] = buf[k, j, b] + f64(v[i, b])

    @kernel
    def observe(xi: A, eta: A, fx: A, ft: A, gx: A, gt: A, arch: I2, W: int, n: int, tau0: f64,
                slot: int, rows: D3, profile: int, hd: int, mean_d: f64, umax: f64, bpu: f64, bins: int,
                counts: C3, hub: D3, rd: int, half: int, h: f64, source: int, rbuf: D3, rxbuf: D3,
                pd: int, pbuf: D3):
        b = wp.tid()
        inv = f64(1.0) / f64(W)
        if profile != 0:
            na = int(0)
            depth = f64(n) * tau0            # the generation's depth: point i's is depth + η_i
            s_t = R.total(ft, b, W, f64(0.0))
            s_x = R.total(fx, b, W, f64(0.0))
            s_d = R.total(eta, b, W, depth)
            for j in range(W):
                na = na + arch[j, b]
            m_t = s_t * inv
            m_x = s_x * inv
            m_d = s_d * inv
            q_t = R.squares(ft, b, W, f64(0.0), m_t)
            q_x = R.squares(fx, b, W, f64(0.0), m_x)
            q_d = R.squares(eta, b, W, depth, m_d)
            rows[0, slot, b] = s_t
            rows[1, slot, b] = q_t
            rows[2, slot, b] = s_x
            rows[3, slot, b] = q_x
            rows[4, slot, b] = s_d
            rows[5, slot, b] = q_d
            rows[6, slot, b] = f64(na) / f64(W)
        if hd >= 0:
            s_u = f64(0.0)
            for i in range(W):
                u = f64(ft[i, b]) / mean_d
                k = O.hist_bin_finite(u, umax, bpu, bins) + 1
                counts[hd, k, b] = counts[hd, k, b] + 1
                s_u = s_u + u
            m_u = s_u * inv
            q_u = f64(0.0)
            for i in range(W):
                e = f64(ft[i, b]) / mean_d - m_u
                q_u = q_u + e * e
            hub[hd, 0, b] = s_u
            hub[hd, 1, b] = q_u
        if wp.static(response):
            cx = f64(0.0)
            for i in range(W):
                x = O.centred_x(f64((i + half) % W) + f64(xi[i, b]), h, source, W, 1)
                cx = cx + f64(gt[i, b]) * x
            rows[7, slot, b] = cx
            if rd >= 0:
                bin_columns(rbuf, rd, b, xi, gt, half, W)
                bin_columns(rxbuf, rd, b, xi, gx, half, W)
        if pd >= 0:
            bin_columns(pbuf, pd, b, xi, ft, half, W)

    return observe
