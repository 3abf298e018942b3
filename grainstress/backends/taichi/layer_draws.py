"""Uniform draws of one block of K neighbouring grains of a line of a 2+1-D layer (Taichi).

The counter of draw d for the grains of line j, x block ``blk``, row t is
(blk, t, d + 2^8·j, stream) with key (seed, realisation)
(:func:`grainstress.formulae.uniform.layer_draw`); lane ℓ of the block takes word ℓ (float32,
K = 4) or words 2ℓ, 2ℓ+1 (float64, K = 2), as :mod:`.draws` does for a 2D row.
"""
from __future__ import annotations

import taichi as ti

from grainstress.formulae.philox import GENERATORS
from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.backends.taichi.prims import physics, real_type


def make_layer_draws(precision: str, n_draws: int, stream: int, rng: str = "philox4x32-10"):
    """``ti.func(seed, r, t, j, blk) -> Matrix(K, max(n_draws, 1))``: u[lane, d] on (0, 1)."""
    F = physics(precision)
    philox = getattr(F, GENERATORS[rng])
    real = real_type(precision)
    K = COLUMNS_PER_CALL[precision]
    width = max(n_draws, 1)

    @ti.func
    def draws(seed, r, t, j, blk):
        u = ti.Matrix.zero(real, K, width)
        for d in ti.static(range(n_draws)):
            x0, x1, x2, x3 = philox(ti.u32(blk), ti.u32(t), F.layer_draw(ti.u32(d), ti.u32(j)), ti.u32(stream),
                                    seed, ti.u32(r))
            if ti.static(K == 4):
                u[0, d] = F.u01_f32(x0)
                u[1, d] = F.u01_f32(x1)
                u[2, d] = F.u01_f32(x2)
                u[3, d] = F.u01_f32(x3)
            else:
                u[0, d] = F.u01_f64(x0, x1)
                u[1, d] = F.u01_f64(x2, x3)
        return u

    return draws
