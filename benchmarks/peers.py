"""Peers, each written the way a physicist would write it (N = 2 uniform q, staggered lattice,
histogram of w/<w> at the bottom).  They share nothing with grainstress (only the benchmarks'
timing loop)."""
from __future__ import annotations

import time

import numpy as np

from .timing import best_of


def numpy_plain(silos, columns, rows, precision):
    """Vectorised NumPy: one ``rng.random`` and one ``np.roll`` per row."""
    dt = np.float32 if precision == "float32" else np.float64
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    w = np.ones((silos, columns), dt)
    for t in range(1, rows):
        q = rng.random((silos, columns), dtype=dt)
        w = 1 + q * w + np.roll((1 - q) * w, 1, axis=1)
    np.histogram(w / rows, bins=64, range=(0, 8))
    return time.perf_counter() - t0


def jax_scan(silos, columns, rows, precision, repeat=3):
    """JAX ``lax.scan`` over rows with ``jax.random``; compiled once, then timed."""
    import jax

    if precision == "float64":
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    dt = jnp.float32 if precision == "float32" else jnp.float64

    @jax.jit
    def simulate(key):
        def step(w, k):
            q = jax.random.uniform(k, w.shape, dtype=dt)
            return 1 + q * w + jnp.roll((1 - q) * w, 1, axis=1), None

        w0 = jnp.ones((silos, columns), dt)
        w, _ = jax.lax.scan(step, w0, jax.random.split(key, rows - 1))
        return jnp.histogram(w / rows, bins=64, range=(0, 8))[0]

    key = jax.random.PRNGKey(0)
    simulate(key).block_until_ready()
    return best_of(lambda: simulate(key).block_until_ready(), repeat)


def cupy_loop(silos, columns, rows, precision, repeat=3):
    """CuPy: the NumPy script with ``cupy`` for ``numpy``."""
    import cupy as cp

    dt = cp.float32 if precision == "float32" else cp.float64

    def once():
        w = cp.ones((silos, columns), dt)
        for t in range(1, rows):
            q = cp.random.random((silos, columns), dtype=dt)
            w = 1 + q * w + cp.roll((1 - q) * w, 1, axis=1)
        h = cp.histogram(w / rows, bins=64, range=(0, 8))[0]
        cp.cuda.Stream.null.synchronize()
        return h

    once()
    return best_of(once, repeat)


def jax_scan_layers(silos, width, rows, precision, repeat=3):
    """The 2+1-D q-model of ``benchmarks/layers.py`` in JAX: ``lax.scan`` over pairs of rows of W × W layers.

    Square lattice, N = 4 (each grain on the 2 × 2 below: legs (dx, dy) = (-1|0, -1|0) on even rows,
    (0|1, 0|1) on odd ones), uniform q (q_k = e_k/Σe, e_k = -ln u_k), periodic sides, the histogram of
    w/<w> at the bottom; ``jax.random`` draws, so its numbers are not grainstress's.  Compiled once, then
    timed.  JAX is imported here only (it is not a dependency of grainstress).
    """
    import jax

    if precision == "float64":
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    dt = jnp.float32 if precision == "float32" else jnp.float64
    tiny = float(jnp.finfo(dt).tiny)
    even = ((-1, -1), (0, -1), (-1, 0), (0, 0))
    odd = ((0, 0), (1, 0), (0, 1), (1, 1))

    def row(w, k, offsets):
        e = -jnp.log(jax.random.uniform(k, (4,) + w.shape, dtype=dt, minval=tiny, maxval=1.0))
        T = (e / e.sum(axis=0)) * w
        return 1 + sum(jnp.roll(T[n], (dy, dx), axis=(1, 2)) for n, (dx, dy) in enumerate(offsets))

    @jax.jit
    def simulate(key):
        def pair(w, k):
            k0, k1 = jax.random.split(k)
            return row(row(w, k0, even), k1, odd), None

        w = jnp.ones((silos, width, width), dt)
        n_pairs, extra = divmod(rows - 1, 2)
        w, _ = jax.lax.scan(pair, w, jax.random.split(key, n_pairs))
        if extra:
            w = row(w, jax.random.fold_in(key, rows), even)
        return jnp.histogram(w / rows, bins=64, range=(0, 8))[0]

    key = jax.random.PRNGKey(0)
    simulate(key).block_until_ready()
    return best_of(lambda: simulate(key).block_until_ready(), repeat)


def _tensorial3d_simulate(silos, width, rows, precision, *, p_max=0.5, tan_psi=1.0, p_fixed=None, body=1.0,
                          out="histogram"):
    """The jitted ``simulate(key, top)`` of :func:`jax_scan_tensorial3d` (``top``: F_t of row 0, (silos, W, W)).

    ``out = "histogram"``: the 64 counts of σzz/``rows`` on [0, 8) at the bottom (what is timed);
    ``"layers"``: ((F_t, F_x, F_y) of the bottom row, per row and realisation the layer means of F_t and of
    |F_t| + |F_x| + |F_y|, (rows, silos, 2)).
    """
    import jax

    if precision == "float64":
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    dt_ = jnp.float32 if precision == "float32" else jnp.float64
    inv_n, two_r, tp = dt_(0.25), dt_(2.0 * (1.0 / tan_psi)), dt_(tan_psi)
    shape = (silos, width, width)

    def emit(state, d):
        """Row t+1 from row t (square star: legs k = 0..3 along +x, -x, +y, -y, offsets (di, dj) of the same
        sign): f_k = (d·F_t + 2r e_k·F_h)/4, h_k = tan ψ f_k, the vertical leg takes the rest; sums in
        increasing k, as :mod:`grainstress.models.tensorial3d.numpy`."""
        ft, fx, fy = state
        f = [inv_n * (d * ft + two_r * fx), inv_n * (d * ft + two_r * -fx),
             inv_n * (d * ft + two_r * fy), inv_n * (d * ft + two_r * -fy)]
        hx = [tp * f[0], -(tp * f[1])]
        hy = [tp * f[2], -(tp * f[3])]
        ct = dt_(body) + (ft - (((f[0] + f[1]) + f[2]) + f[3]))
        for fk, (di, dj) in zip(f, ((1, 0), (-1, 0), (0, 1), (0, -1))):
            ct = ct + jnp.roll(fk, (dj, di), axis=(1, 2))
        cx = fx - (hx[0] + hx[1])
        cx = cx + jnp.roll(hx[0], 1, axis=2)
        cx = cx + jnp.roll(hx[1], -1, axis=2)
        cy = fy - (hy[0] + hy[1])
        cy = cy + jnp.roll(hy[0], 1, axis=1)
        cy = cy + jnp.roll(hy[1], -1, axis=1)
        return ct, cx, cy

    def step(state, k):
        if p_fixed is None:
            d = dt_(1.0) - dt_(p_max) * jax.random.uniform(k, shape, dtype=dt_)
        else:
            d = dt_(1.0 - p_fixed)
        new = emit(state, d)
        return new, (moments(new) if out == "layers" else None)

    def moments(state):
        ft, fx, fy = state
        return jnp.stack([ft.mean(axis=(1, 2)), (jnp.abs(ft) + jnp.abs(fx) + jnp.abs(fy)).mean(axis=(1, 2))], axis=-1)

    @jax.jit
    def simulate(key, top):
        zero = jnp.zeros(shape, dt_)
        state = (top.astype(dt_), zero, zero)
        state, means = jax.lax.scan(step, state, jax.random.split(key, rows - 1))
        if out == "histogram":
            return jnp.histogram(state[0] / rows, bins=64, range=(0, 8))[0]
        return state, jnp.concatenate([moments((top.astype(dt_), zero, zero))[None], means])

    return simulate


def jax_tensorial3d_layers(silos, width, rows, precision, *, p_max=0.5, tan_psi=1.0, p_fixed=None, body=1.0,
                           top=None, seed=0):
    """The rows of :func:`jax_scan_tensorial3d` as NumPy arrays, for checking the scheme: ((F_t, F_x, F_y) at the
    bottom, (silos, W, W) each; per row and realisation the layer means of F_t and of |F_t| + |F_x| + |F_y|,
    (rows, silos, 2)).  ``top`` is F_t of row 0 (default ``body`` everywhere: the benchmark scene's)."""
    import jax

    simulate = _tensorial3d_simulate(silos, width, rows, precision, p_max=p_max, tan_psi=tan_psi, p_fixed=p_fixed,
                                     body=body, out="layers")
    if top is None:
        top = np.full((silos, width, width), body)
    state, means = simulate(jax.random.PRNGKey(seed), np.asarray(top))
    return tuple(np.asarray(c) for c in state), np.asarray(means)


def jax_scan_tensorial3d(silos, width, rows, precision, repeat=3, *, p_max=0.5, tan_psi=1.0, p_fixed=None):
    """The 2+1-D tensorial model of ``benchmarks/tensorial3d.py`` in JAX: ``lax.scan`` over rows of W × W layers.

    The three-leg model on square layers (``model.kind = "three_leg_3d"``, the scene
    :func:`benchmarks.tensorial3d.tensorial3d_scene`): each grain holds (F_t, F_x, F_y) = (σzz, σxz, σyz) and
    passes it to the grain below (the vertical leg) and to that grain's 4 neighbours (legs along ±x, ±y):
    f_k = ((1 - p)·F_t + 2r·e_k·F_h)/4, h_k = tan ψ·f_k, the vertical leg the rest
    (:mod:`grainstress.models.tensorial3d.formulae.emission`); the body force 1 per grain, top row F_t = 1,
    F_h = 0; p uniform on [0, ``p_max``] per grain (``jax.random``, so its numbers are not grainstress's;
    ``p_fixed``: that p for every grain, no draws), tan ψ = 1, periodic sides, the histogram of
    σzz/<σzz> at the bottom.  State per row: three layers (float32: at the least 12 bytes read and 12
    written per grain, where XLA fuses the draws of p into the row).  Compiled once, then timed.  JAX is
    imported here only.
    """
    import jax

    simulate = _tensorial3d_simulate(silos, width, rows, precision, p_max=p_max, tan_psi=tan_psi, p_fixed=p_fixed)
    key = jax.random.PRNGKey(0)
    top = jax.numpy.ones((silos, width, width), jax.numpy.float32 if precision == "float32" else jax.numpy.float64)
    simulate(key, top).block_until_ready()
    return best_of(lambda: simulate(key, top).block_until_ready(), repeat)
