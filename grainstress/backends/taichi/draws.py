"""Uniform draws of one block of K neighbouring columns: one Philox call per draw index.

Implements the word allocation of :mod:`grainstress.formulae.uniform`: for
draw d of the grains of row t in column block ``blk`` (columns
blk·K ... blk·K + K - 1), the counter is (blk, t, d, stream) and the key
(seed, realisation); lane ℓ of the block takes word ℓ (float32, K = 4) or
words 2ℓ, 2ℓ+1 (float64, K = 2).  So one Philox4x32-10 evaluation serves
K grains, never one.
"""
from __future__ import annotations

import taichi as ti

from grainstress.formulae.philox import GENERATORS
from grainstress.backends.taichi.prims import physics, real_type
from grainstress.backends.precision import Precision


def make_draws(precision: str, n_draws: int, stream: int, rng: str = "philox4x32-10"):
    """``ti.func(seed, r, t, blk) -> Matrix(K, max(n_draws, 1))``: u[lane, d] on (0, 1).

    ``rng``: the generator (``run.rng``); only its rounds are compiled.
    """
    F = physics(precision)
    philox = getattr(F, GENERATORS[rng])
    real = real_type(precision)
    K = Precision(precision).columns_per_call
    width = max(n_draws, 1)

    @ti.func
    def draws(seed, r, t, blk):
        u = ti.Matrix.zero(real, K, width)
        for d in ti.static(range(n_draws)):
            x0, x1, x2, x3 = philox(ti.u32(blk), ti.u32(t), ti.u32(d), ti.u32(stream), seed, ti.u32(r))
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


@ti.func
def lane_draws(u, lane):
    """The uniforms of one grain (one lane of its block) as a Vector: draw d at [d]."""
    return ti.Vector([u[lane, d] for d in ti.static(range(u.m))])
