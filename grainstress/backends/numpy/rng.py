"""Counter-based uniforms for whole rows, shape (batch, width) per draw, and whole 2+1-D layers,
(batch, width, width).

Implements the word allocation documented in :mod:`grainstress.formulae.uniform`.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.backends.numpy.prims import F64, PHILOX, u01_f32, u01_f64


def row_uniforms(seed: int, realisations: np.ndarray, row: int, width: int, draw: int,
                 stream: int, precision: str, rng: str = "philox4x32-10") -> np.ndarray:
    """Uniform draws u(seed, r, row, i, draw, stream) for r in ``realisations``, i < width.

    ``rng``: the generator (``run.rng``, :data:`grainstress.formulae.philox.GENERATORS`).

    Returns an array of shape (len(realisations), width) in ``precision``.
    """
    K = COLUMNS_PER_CALL[precision]
    nblk = -(-width // K)
    r = np.asarray(realisations, dtype=np.uint32)[:, None]
    shape = (r.shape[0], nblk)
    c0 = np.broadcast_to(np.arange(nblk, dtype=np.uint32)[None, :], shape)
    c1 = np.full(shape, row, dtype=np.uint32)
    c2 = np.full(shape, draw, dtype=np.uint32)
    c3 = np.full(shape, stream, dtype=np.uint32)
    k0 = np.full(shape, seed, dtype=np.uint32)
    k1 = np.broadcast_to(r, shape)
    words = np.stack(PHILOX[rng](c0, c1, c2, c3, k0, k1), axis=-1)  # (B, nblk, 4)
    if precision == "float32":
        u = u01_f32(words).reshape(shape[0], nblk * 4)
    else:
        u = u01_f64(words[..., 0::2], words[..., 1::2]).reshape(shape[0], nblk * 2)
    return u[:, :width]


def layer_uniforms(seed: int, realisations: np.ndarray, row: int, width: int, draw: int,
                   stream: int, precision: str, rng: str = "philox4x32-10") -> np.ndarray:
    """Uniform draws of every grain of a 2+1-D layer of width × width grains.

    The counter of grain (x index i, y index j) is (i // K, row, d + 2^8·j, stream) with key
    (seed, realisation) (:func:`grainstress.formulae.uniform.layer_draw`): line j = 0 is
    :func:`row_uniforms` of the same row.  Returns shape (len(realisations), width (y), width (x))
    in ``precision``.
    """
    K = COLUMNS_PER_CALL[precision]
    nblk = -(-width // K)
    r = np.asarray(realisations, dtype=np.uint32)[:, None, None]
    shape = (r.shape[0], width, nblk)
    c0 = np.broadcast_to(np.arange(nblk, dtype=np.uint32)[None, None, :], shape)
    c1 = np.full(shape, row, dtype=np.uint32)
    c2 = np.broadcast_to(F64.layer_draw(draw, np.arange(width, dtype=np.uint32))[None, :, None], shape)
    c3 = np.full(shape, stream, dtype=np.uint32)
    k0 = np.full(shape, seed, dtype=np.uint32)
    k1 = np.broadcast_to(r, shape)
    words = np.stack(PHILOX[rng](c0, c1, c2, c3, k0, k1), axis=-1)  # (B, W, nblk, 4)
    if precision == "float32":
        u = u01_f32(words).reshape(shape[0], width, nblk * 4)
    else:
        u = u01_f64(words[..., 0::2], words[..., 1::2]).reshape(shape[0], width, nblk * 2)
    return u[:, :, :width]
