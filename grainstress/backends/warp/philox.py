"""Philox words for one block of K columns, and the uniforms they give each column.

The word allocation is the one of :mod:`grainstress.formulae.uniform`: the
grain at (row t, column i) with draw d of ``stream`` uses the call with
counter (i // K, t, d, stream) and key (seed, realisation); column i takes
word i % 4 (float32, K = 4) or words 2(i % 2), 2(i % 2)+1 (float64, K = 2).
2+1-D layers add the line j to the draw word (:func:`layer_loader`).
A kernel loads the words of a block once (:func:`loader`) and every column
of the block reads its uniforms from them (:func:`uniform`), so one call
serves K parents.
"""

from functools import lru_cache

import warp as wp

from grainstress.formulae.philox import GENERATORS
from grainstress.backends.warp.prims import F, REAL


@lru_cache(maxsize=None)
def words_type(draws: int):
    """Local matrix of the words of one block: one row of 4 words per draw (at least one row)."""
    return wp.types.matrix(shape=(max(1, draws), 4), dtype=wp.uint32)


@lru_cache(maxsize=None)
def loader(draws: int, rng: str = "philox4x32-10"):
    """``load(seed, r, blk, row, stream)``: the Philox words of draws 0..draws-1 for one block.

    ``rng``: the generator (``run.rng``), a closure constant, so only its rounds are compiled.
    """
    WM = words_type(draws)
    # integer-only: the same for both precisions
    philox = getattr(F["float64"], GENERATORS[rng])

    @wp.func
    def load(seed: wp.uint32, r: wp.uint32, blk: int, row: int, stream: int):
        m = WM()
        for d in range(wp.static(draws)):
            w0, w1, w2, w3 = philox(wp.uint32(blk), wp.uint32(row), wp.uint32(d), wp.uint32(stream), seed, r)
            m[d, 0] = w0
            m[d, 1] = w1
            m[d, 2] = w2
            m[d, 3] = w3
        return m

    return load


@lru_cache(maxsize=None)
def layer_loader(draws: int, rng: str = "philox4x32-10"):
    """``load(seed, r, blk, row, j, stream)``: the words of draws 0..draws-1 for one block of line j of a
    2+1-D layer: counter (blk, row, d + 2^8·j, stream) (:func:`grainstress.formulae.uniform.layer_draw`)."""
    WM = words_type(draws)
    philox = getattr(F["float64"], GENERATORS[rng])
    word = F["float64"].layer_draw

    @wp.func
    def load(seed: wp.uint32, r: wp.uint32, blk: int, row: int, j: int, stream: int):
        m = WM()
        for d in range(wp.static(draws)):
            w0, w1, w2, w3 = philox(wp.uint32(blk), wp.uint32(row), word(wp.uint32(d), wp.uint32(j)), wp.uint32(stream),
                                    seed, r)
            m[d, 0] = w0
            m[d, 1] = w1
            m[d, 2] = w2
            m[d, 3] = w3
        return m

    return load


@lru_cache(maxsize=None)
def uniform(precision: str, draws: int):
    """``u(m, d, s)``: uniform of draw d for column s of the block whose words are ``m``."""
    WM = words_type(draws)
    Fp = F[precision]
    if precision == "float32":
        @wp.func
        def u(m: WM, d: int, s: int):
            return Fp.u01_f32(m[d, s])
    else:
        @wp.func
        def u(m: WM, d: int, s: int):
            return Fp.u01_f64(m[d, 2 * s], m[d, 2 * s + 1])
    return u


__all__ = ["layer_loader", "loader", "uniform", "words_type", "REAL"]
