"""The band-limited noise (law ``band``) of the Warp tensorial kernels: its phases and its field.

A band noise of M modes (``TSpec.band``: its STREAM_COEF draw index d and M) reads, per realisation r
and block of rows (crow = t // ℓ_t), the M phases u_n (n = 1..M) that the NumPy reference draws as
``_uniforms(rs, crow, d, STREAM_COEF, M)`` (``TKernel._band_uniforms``): the uniforms of a row of M
"columns", column n - 1 taking word (n - 1) % K of the Philox call with counter
((n - 1) // K, crow, d, STREAM_COEF) and key (seed, r), as every row draw
(:mod:`grainstress.formulae.uniform`, :func:`grainstress.backends.numpy.rng.row_uniforms`).  With
antithetic pairs (``TSpec.antithetic``) the key is (seed, r // 2) and realisation r's phases are
:func:`~grainstress.models.tensorial.formulae.noise.antithetic_phase` (u, r % 2).

The words ride in the parent's words matrix ``m`` (:func:`.emit.parent_pieces`) after the ND rows of the
column draws, which the parent reloads per block of K columns and which leave these rows alone: noise b
(``TSpec.band`` order) holds rows ``first[b]`` .. ``first[b]`` + ⌈M_b/K⌉ - 1, loaded once per row and
thread by :func:`loader` (⌈M_b/K⌉ Philox calls, counted in ``calls``); with antithetic pairs one more
row holds the parity r % 2 in its word 0 (:func:`rows`).

The field at column x (:func:`mode_sum`): Σ_{n=1..M} band_mode((n x mod W)/W, u_n), summed in increasing
n from the first mode as NumPy's ``sum(axis=1)`` over the (batch, mode, column) table; n x mod W in
integers ((n - 1) x mod W + x, less W at most once), then one float64 division rounded to the run's
precision, as ``TKernel._band_phases`` (an int64 array divided by the width, then ``astype``).  The
coefficient is noise_band(sum, σ, M) (:func:`.site.coef_value`), which reads it from the parent's vector of
band sums (:func:`sums`: one entry per band noise).  Per grain and band noise: M cosines; nothing of this
module is compiled into a spec without a band noise.

The field is the same for the ℓ_t rows of a block (its phases are the block's), so the memory schemes
(SWEEP, ROWS: :func:`.emit.row_emitter`) compute it on a block's first row only (t % ℓ_t = 0, where
they also load the phases) and keep it for the block's other rows in the state array's cache channels
(:func:`cache`: channel 2 + b of ``f``, parity 0, at the grain's column).  A ROWS thread computes its
halo parents' sums itself on the first row and stores only the columns it owns; on the block's later
rows it reads the halo columns its neighbours stored (an earlier launch).  The cached value is the sum
that the first row computed, so the bits do not change; the cost per grain falls from M cosines to
M/ℓ_t, and the phases' Philox calls from one set per row to one per block.
"""

from functools import lru_cache

import warp as wp

from grainstress.backends.warp import philox
from grainstress.backends.warp.prims import REAL
from grainstress.models.tensorial.warp.spec import PARAMS, STREAM_COEF, TF, TSpec, generator


def phase_calls(spec: TSpec) -> tuple[int, ...]:
    """The Philox calls of each band noise's M phases: ⌈M/K⌉ (one words-matrix row each)."""
    return tuple(-(-modes // spec.K) for _, modes in spec.band)


def rows(spec: TSpec) -> tuple[tuple[int, ...], int, int]:
    """(the first row of each band noise, the parity row or -1, the rows of the words matrix) of ``spec``.

    Without a band noise: ((), -1, ND), the column draws' matrix alone."""
    at, first = len(spec.draws), []
    for n in phase_calls(spec):
        first.append(at)
        at += n
    par = at if spec.antithetic else -1
    return tuple(first), par, at + (1 if spec.antithetic else 0)


def words_type(spec: TSpec):
    """The words matrix of the parent's draws: column draws, then the band phases (:func:`rows`)."""
    return philox.words_type(rows(spec)[2])


@lru_cache(maxsize=None)
def loader(spec: TSpec):
    """``m, calls = load(m, prm, r, crow, calls)``: the band phases' words of realisation r for the block
    of rows crow, written into rows ``first[b]``.. of m (and the parity row), the Philox calls counted."""
    WM, Params = words_type(spec), PARAMS[spec.precision]
    first, par, _ = rows(spec)
    anti = spec.antithetic
    per_noise = phase_calls(spec)
    calls_per_row = sum(per_noise)
    chain = _keep(WM, Params)
    for (d, _), base, n in zip(spec.band, first, per_noise):
        chain = _one(spec, WM, Params, chain, base, d, n)

    @wp.func
    def load(m_in: WM, prm: Params, r: wp.uint32, crow: int, calls: int):
        key = r
        if wp.static(anti):
            key = r >> wp.uint32(1)
        m = chain(m_in, prm, key, crow)
        if wp.static(anti):
            m[par, 0] = r & wp.uint32(1)
        return m, calls + calls_per_row

    return load


def _keep(WM, Params):
    @wp.func
    def keep(m_in: WM, prm: Params, key: wp.uint32, crow: int):
        return WM(m_in)
    return keep


def _one(spec: TSpec, WM, Params, prev, base: int, d: int, calls: int):
    """``prev`` then the words of one band noise: draw d, Philox calls c = 0..calls-1 into rows base + c."""
    gen = generator(spec)

    @wp.func
    def load_one(m_in: WM, prm: Params, key: wp.uint32, crow: int):
        m = prev(m_in, prm, key, crow)
        for c in range(calls):
            w0, w1, w2, w3 = gen(wp.uint32(c), wp.uint32(crow), wp.uint32(d), wp.uint32(STREAM_COEF), prm.seed, key)
            m[base + c, 0] = w0
            m[base + c, 1] = w1
            m[base + c, 2] = w2
            m[base + c, 3] = w3
        return m

    return load_one


@lru_cache(maxsize=None)
def mode_sum(spec: TSpec, b: int):
    """``s = mode_sum(m, j)``: Σ_n band_mode((n j mod W)/W, u_n) of band noise b at column j (see the module doc)."""
    real, Fp, W, K = REAL[spec.precision], TF[spec.precision], spec.width, spec.K
    WM = words_type(spec)
    first, par, nrows = rows(spec)
    base, modes = first[b], spec.band[b][1]
    u = philox.uniform(spec.precision, nrows)
    if spec.antithetic:
        @wp.func
        def phase(m: WM, i: int):
            """u_{i+1} of realisation r: pair r // 2's, shifted by (r % 2)/2."""
            return Fp.antithetic_phase(u(m, base + i // K, i % K), real(m[par, 0]))
    else:
        @wp.func
        def phase(m: WM, i: int):
            return u(m, base + i // K, i % K)

    @wp.func
    def total(m: WM, j: int):
        s = real(0.0)
        k = int(0)                  # n j mod W for n = i + 1
        # W as variables before the loop (Warp 1.19 folds a closure constant used as int and as float64
        # in one loop into one variable of one type)
        w = int(W)
        den = wp.float64(W)
        for i in range(modes):      # a run-time loop (no wp.static inside: Warp would unroll it)
            k = k + j
            if k >= w:
                k = k - w
            s = s + Fp.band_mode(real(wp.float64(k) / den), phase(m, i))
        return s

    return total


def sums_type(spec: TSpec):
    """The vector of a parent's band sums: one entry per band noise (length 1 without one)."""
    return wp.types.vector(length=max(1, len(spec.band)), dtype=REAL[spec.precision])


@lru_cache(maxsize=None)
def sums(spec: TSpec):
    """``v = sums(m, j)``: :func:`mode_sum` of every band noise at column j, as a :func:`sums_type`
    (zeros without a band noise)."""
    WM, BV = words_type(spec), sums_type(spec)

    @wp.func
    def none(m: WM, j: int):
        return BV()

    chain = none
    for b in range(len(spec.band)):
        chain = _add_sum(chain, b, mode_sum(spec, b), WM, BV)
    return chain


def _add_sum(prev, b: int, total, WM, BV):
    @wp.func
    def add(m: WM, j: int):
        v = prev(m, j)
        v[b] = total(m, j)
        return v
    return add


@lru_cache(maxsize=None)
def cache(spec: TSpec, load, store):
    """``(get, put)``: ``v = get(f, j, b)`` and ``put(f, j, b, v)``, the band sums of column j of realisation
    b in the cache channels of the state array (channel 2 + band noise, parity 0; ``load``/``store`` of
    :func:`.site.layout`)."""
    BV, nb = sums_type(spec), len(spec.band)
    A4 = wp.array4d(dtype=REAL[spec.precision])

    @wp.func
    def get(f: A4, j: int, b: int):
        v = BV()
        for i in range(wp.static(nb)):
            v[i] = load(f, 2 + i, 0, j, b)
        return v

    @wp.func
    def put(f: A4, j: int, b: int, v: BV):
        for i in range(wp.static(nb)):
            store(f, 2 + i, 0, j, b, v[i])

    return get, put


__all__ = ["cache", "loader", "mode_sum", "phase_calls", "rows", "sums", "sums_type", "words_type"]
