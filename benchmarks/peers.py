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
