"""Device buffers of one batch capacity, allocated only for what the plan asks.

Per realisation (``cap`` of them; state O(batch x width), independent of
the height):

* ``S`` (b, ch, 2, W), ``T`` (b, ch, N, W) in the state precision, stored flat
  (:func:`.index.flat_shape`); ``T`` only where the leg amounts go through
  memory (not in the register window of :mod:`.window`);
* ``PR`` (b, rows per chunk, tiles, channels): per-row partials (float64);
* ``PH``, ``PC``, ``RS``: partials at the histogram, correlation and response depths;
* ``RC`` (b, tiles): Philox evaluations made (int64).

Per granule: ``AD`` (g, H, channels), ``AH``, ``AC``, ``AR`` (float64) and the
histogram counts ``HC`` (g, depths, bins + 2) (int64).  ``FW`` holds the full
fields of the first 64 realisations, only with ``observe.fields``.  An
absent buffer is a one-element placeholder that no compiled kernel touches
(its code is removed by ``ti.static``).
"""
from __future__ import annotations

import types

import numpy as np
import taichi as ti

from grainstress.observables.moments import GRANULE
from grainstress.backends.taichi.index import flat_shape, shape
from grainstress.backends.taichi.prims import real_type
from grainstress.backends.contract import MAX_FIELDS

PARTIAL_BUDGET_BYTES = 64 << 20   # bound on PR: sets the rows per chunk


def arg_types(real, state_ndim: int) -> types.SimpleNamespace:
    """The kernels' annotations of the buffers (dtype and ndim as :class:`Buffers` allocates them)."""
    nd = ti.types.ndarray

    def f64(ndim):
        return nd(dtype=ti.f64, ndim=ndim)

    return types.SimpleNamespace(S=nd(dtype=real, ndim=state_ndim), T=nd(dtype=real, ndim=state_ndim),
                                 PR=f64(4), PH=f64(4), PC=f64(4), RS=f64(3), FW=f64(4),
                                 HC=nd(dtype=ti.i64, ndim=3), RC=nd(dtype=ti.i64, ndim=2),
                                 DX=nd(dtype=ti.i32, ndim=2), AD=f64(3), AH=f64(3), AC=f64(4), AR=f64(4))


class Buffers:
    def __init__(self, plan, sp, cap: int, b_last: bool, leg_amounts: bool = True):
        self.cap = cap
        ng = -(-cap // GRANULE)
        real = real_type(plan.precision)
        f64, i64 = ti.f64, ti.i64
        nhd, ncd, nrd = len(sp.hist_slots), len(sp.corr_slots), len(sp.resp_slots)
        nrd += len(sp.pres_slots)      # RS/AR rows: the response depths, then the pressure depths
        L = plan.corr_max_lag

        def per_real(dtype, *rest, need=True):
            return ti.ndarray(dtype, shape(b_last, cap, *rest)) if need else _dummy(dtype, 1 + len(rest))

        def per_granule(dtype, *rest, need=True):
            return ti.ndarray(dtype, (ng, *rest)) if need else _dummy(dtype, 1 + len(rest))

        if sp.NPR:
            row_bytes = cap * sp.NT * sp.NPR * 8
            self.rows_per_chunk = int(max(1, min(sp.H, PARTIAL_BUDGET_BYTES // row_bytes)))
        else:
            self.rows_per_chunk = sp.H
        self.S = ti.ndarray(real, flat_shape(b_last, cap, sp.CH, 2, sp.W))
        self.T = (ti.ndarray(real, flat_shape(b_last, cap, sp.CH, sp.N, sp.W)) if leg_amounts
                  else _dummy(real, 2 if b_last else 1))
        self.PR = per_real(f64, self.rows_per_chunk, sp.NT, sp.NPR, need=sp.NPR > 0)
        self.PH = per_real(f64, nhd, sp.NT, 2, need=nhd > 0)
        self.PC = per_real(f64, ncd, sp.NT, L + 2, need=ncd > 0)
        self.RS = per_real(f64, nrd, sp.W, need=nrd > 0)
        self.RC = per_real(i64, sp.NT)
        self.FW = (ti.ndarray(f64, (min(cap, MAX_FIELDS), sp.CH, sp.H, sp.W)) if plan.fields
                   else _dummy(f64, 4))
        self.HC = per_granule(i64, nhd, plan.hist_bins + 2, need=nhd > 0)
        self.AD = per_granule(f64, sp.H, sp.NAD, need=sp.NAD > 0)
        self.AH = per_granule(f64, nhd, 2, need=nhd > 0)
        self.AC = per_granule(f64, ncd, L + 2, 2, need=ncd > 0)
        self.AR = per_granule(f64, nrd, sp.W, 2, need=nrd > 0)
        kinds = (sp.hist_slots, sp.corr_slots, sp.resp_slots) + ((sp.pres_slots,) if sp.pres_slots else ())
        dx = np.full((sp.H, len(kinds)), -1, np.int32)
        for col, slots in enumerate(kinds):
            for j, d in enumerate(slots):
                dx[d - 1, col] = j
        self.DX = ti.ndarray(ti.i32, dx.shape)
        self.DX.from_numpy(dx)


def _dummy(dtype, ndim: int):
    return ti.ndarray(dtype, (1,) * ndim)


_NOMINAL: dict = {}


def nominal_field(plan):
    """``plan.nominal_means`` (<w> at depths 1..H, exact also under a sandpile) as a float64 field of
    shape (H,), made once per plan (the observers read <w>_d from it instead of re-deriving it)."""
    f = _NOMINAL.get(plan)
    if f is None:
        f = ti.field(ti.f64, shape=max(1, plan.height))
        f.from_numpy(np.asarray(plan.nominal_means, dtype=np.float64))
        _NOMINAL[plan] = f
    return f
