"""Device-side pre-merge of a batch's granule summaries, in the merge tree's order (same bits as the host).

The runner's :class:`grainstress.observables.moments.MergeTree` merges a batch of granules
[g0, g0 + G) as the aligned blocks of :func:`grainstress.observables.moments.blocks`, each a perfect
binary tree of Chan merges (left before right at every level), and inserts each block's node.  Here
the same merges run on the device, one launch per tree level with one thread per (block, pair, element),
in place in a scratch copy of the granule summaries, with Chan's formula written exactly as
:meth:`Moments.merge` evaluates it (float64, no contraction into FMAs: ``fuse_fp`` off; the counts
are the same integers, converted once to float64), so every node is the host's bits.  Only the nodes
(at most 2·log2 G of them per batch) cross to the host, instead of G granule summaries.

Integer counts (``hist_counts``) add exactly in any order; the per-granule histogram fractions
(``hist_frac``, :func:`grainstress.observables.histogram.granule_fractions`) are formed per granule on
the device first and merged like any Moments (one sample per granule).  For the runner's guard
(:mod:`grainstress.runners.guard`) the element-wise maximum over granules of the per-granule standard
deviation is kept for the keys it checks (a maximum is exact in any order).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import warp as wp

from grainstress.backends.warp.launch import inputs
from grainstress.observables.moments import GRANULE, Moments, blocks

wp.set_module_options({"fuse_fp": False, "enable_backward": False})

F2 = wp.array2d(dtype=wp.float64)
I2 = wp.array2d(dtype=wp.int64)
I1 = wp.array(dtype=wp.int32)


@wp.func
def _count(x: int, length: int, nb: int, per: wp.int64, unit: int):
    """The count n of granules [x, x + length) of the batch: realisations x ``per`` (unit 0) or granules (1)."""
    n = wp.int64(length)
    if unit == 0:
        n = per * wp.int64(wp.min(nb, (x + length) * GRANULE) - x * GRANULE)
    return wp.float64(n)


@wp.func
def _pair(j: int, k: int, starts: I1, levels: I1, level: int):
    """The left granule a = start_j + k·2^(level+1) of pair k of block j at ``level``, or -1 where the
    block has no such level or pair."""
    L = levels[j]
    a = int(-1)
    if level < L and k < (1 << (L - level - 1)):
        a = starts[j] + k * (2 << level)
    return a


@wp.kernel
def chan_level(mean: F2, m2: F2, starts: I1, levels: I1, level: int, nb: int, per: wp.int64, unit: int):
    """Launch dim (blocks, pairs, elements): level ``level`` of every block's perfect tree, in place in
    ``mean``/``m2`` (a scratch copy).  Pair k of block j merges granule a = start_j + k·2^(level+1) with
    b = a + 2^level into a; blocks of fewer levels and pairs beyond a block's do nothing.  The merges of
    one level are independent, so running them in parallel (one launch per level) gives the bits of a
    serial walk of the tree."""
    j, k, e = wp.tid()
    a = _pair(j, k, starts, levels, level)
    if a < 0:
        return
    half = 1 << level
    b = a + half
    na = _count(a, half, nb, per, unit)
    nbb = _count(b, half, nb, per, unit)
    n = na + nbb
    ma = mean[a, e]
    mb = mean[b, e]
    sa = m2[a, e]
    sb = m2[b, e]
    delta = mb - ma
    mu = wp.float64(ma)
    s = wp.float64(sa)
    if na == wp.float64(0.0):
        mu = mb
        s = sb
    elif nbb == wp.float64(0.0):
        mu = ma
        s = sa
    else:
        mu = ma + delta * (nbb / n)
        s = sa + sb + delta * delta * (na * nbb / n)
    mean[a, e] = mu
    m2[a, e] = s


@wp.kernel
def sum_level(counts: I2, starts: I1, levels: I1, level: int):
    """Launch dim (blocks, pairs, elements): level ``level`` of every block's pairwise integer sum, in
    place in ``counts`` (a scratch copy); exact in any order, done as a tree for the parallelism."""
    j, k, e = wp.tid()
    a = _pair(j, k, starts, levels, level)
    if a < 0:
        return
    half = 1 << level
    counts[a, e] = counts[a, e] + counts[a + half, e]


@wp.kernel
def take_roots(src: wp.array2d(dtype=Any), starts: I1, out: wp.array2d(dtype=Any)):
    """Launch dim (blocks, elements): out[j, e] = src[start_j, e], each block's root (the merged moments in
    float64 and the summed counts in int64: both instances are declared here, so a launch loads no module)."""
    j, e = wp.tid()
    out[j, e] = src[starts[j], e]


for _A in (F2, I2):
    wp.overload(take_roots, {"src": _A, "out": _A})


@wp.kernel
def fractions(counts: I2, bins: int, frac: F2, zero: F2):
    """Launch dim (granules, depths): frac[g, d·bins + k] = counts[g, d·(bins+2) + k + 1] / total of the
    depth's bins (under- and over-flow included), 0 where the total is 0; as ``granule_fractions``."""
    g, d = wp.tid()
    c0 = d * (bins + 2)
    tot = wp.int64(0)
    for k in range(bins + 2):
        tot = tot + counts[g, c0 + k]
    total = wp.float64(tot)
    for k in range(bins):
        v = wp.float64(0.0)
        if total > wp.float64(0.0):
            v = wp.float64(counts[g, c0 + k + 1]) / wp.max(total, wp.float64(1.0))
        frac[g, d * bins + k] = v
        zero[g, d * bins + k] = wp.float64(0.0)


STD_CHUNK = wp.constant(64)      # granules per thread of the guard's maximum (then one thread per element over the chunks)


@wp.kernel
def std_max_part(m2: F2, ng: int, nb: int, per: wp.int64, part: F2):
    """Launch dim (chunks, elements): part[c, e] = max over granules [c·STD_CHUNK, ...) of
    sqrt(max(M2, 0) / max(n, 1)) (a maximum: exact in any order)."""
    c, e = wp.tid()
    best = wp.float64(0.0)
    g0 = c * STD_CHUNK
    for g in range(g0, wp.min(ng, g0 + STD_CHUNK)):
        n = wp.max(_count(g, 1, nb, per, 0), wp.float64(1.0))
        best = wp.max(best, wp.sqrt(wp.max(m2[g, e], wp.float64(0.0)) / n))
    part[c, e] = best


@wp.kernel
def max_rows(part: F2, rows: int, out: F2):
    """Launch dim (elements,): out[0, e] = max over the ``rows`` rows of part."""
    e = wp.tid()
    best = wp.float64(0.0)
    for c in range(rows):
        best = wp.max(best, part[c, e])
    out[0, e] = best


@dataclass
class Pending:
    """A table entry whose merge is left to the device: output (mean, m2) arrays with a leading granule
    axis, ``per`` sites per realisation and the host selection ``sel`` (taken after the download)."""

    mean: object
    m2: object
    per: int
    sel: object = np.s_[...]


def _flat(a):
    shape = tuple(a.shape)
    return a.reshape((shape[0], int(np.prod(shape[1:], dtype=np.int64)))), shape


class Premerger:
    """Pre-merges the tables of one kernel's batches; keeps its device scratch between batches."""

    def __init__(self, device):
        self.device = device
        self._scratch: dict = {}

    def _buf(self, tag, shape, dtype):
        key = (tag, tuple(shape), dtype)
        if key not in self._scratch:
            self._scratch[key] = wp.empty(shape, dtype=dtype, device=self.device)
        return self._scratch[key]

    def _roots(self, tag, src, starts, nbk):
        """Each block's root (row start_j of ``src``), as a (blocks, elements) device array."""
        out = self._buf(tag, (nbk, src.shape[1]), src.dtype)
        wp.launch(take_roots, dim=out.shape, device=self.device,
                  inputs=inputs(take_roots, src=src, starts=starts, out=out))
        return out

    def _std_max(self, key, m2, G, B, per):
        """The guard's per-element maximum over the batch's G granules, as a (1, elements) device array."""
        chunks = -(-G // STD_CHUNK)
        part = self._buf("std_part", (chunks, m2.shape[1]), wp.float64)
        wp.launch(std_max_part, dim=part.shape, device=self.device,
                  inputs=inputs(std_max_part, m2=m2, ng=G, nb=B, per=wp.int64(per), part=part))
        out = self._buf(("std", key), (1, m2.shape[1]), wp.float64)
        wp.launch(max_rows, dim=m2.shape[1], device=self.device,
                  inputs=inputs(max_rows, part=part, rows=chunks, out=out))
        return out

    def run(self, table: dict, r0: int, B: int, G: int, request) -> tuple[list, dict]:
        """``(nodes, std_max)`` for the batch of B realisations starting at r0: ``table`` maps keys to
        :class:`Pending` entries or to integer count arrays (device) with a leading granule axis."""
        if not table:
            return [], {}
        dev = self.device
        blk = blocks(r0 // GRANULE, G)
        nbk = len(blk)
        starts = wp.array(np.array([i for i, _ in blk], np.int32), dtype=wp.int32, device=dev)
        levels = wp.array(np.array([L for _, L in blk], np.int32), dtype=wp.int32, device=dev)
        top = max(L for _, L in blk)           # launches per tree: one per level of the largest block
        got, std, merged = {}, {}, {}          # key -> downloads, guard maxima, (src, per) -> downloads
        entries = dict(table)
        counts = entries.get("hist_counts")
        if counts is not None and not isinstance(counts, Pending) and request.hist_frac:
            c2, cshape = _flat(counts)
            nhd, bins = cshape[1], cshape[2] - 2
            fr = self._buf("frac", (G, nhd * bins), wp.float64)
            z = self._buf("zero", (G, nhd * bins), wp.float64)
            wp.launch(fractions, dim=(G, nhd), device=dev,
                      inputs=inputs(fractions, counts=c2, bins=bins, frac=fr, zero=z))
            entries["hist_frac"] = Pending(fr.reshape((G, nhd, bins)), z.reshape((G, nhd, bins)), 0)
        todo = []
        for key, v in entries.items():
            if isinstance(v, Pending):
                m, shape = _flat(v.mean)
                s2, _ = _flat(v.m2)
                if key in request.std_max:
                    std[key] = (self._std_max(key, s2, G, B, v.per), shape, v.sel)
                src = (id(v.mean), id(v.m2), v.per)
                if src not in merged:
                    sm = self._buf(("m", len(merged)), m.shape, wp.float64)
                    ss = self._buf(("s", len(merged)), m.shape, wp.float64)
                    wp.copy(sm, m)
                    wp.copy(ss, s2)
                    unit = 1 if key == "hist_frac" else 0
                    for level in range(top):
                        wp.launch(chan_level, dim=(nbk, 1 << (top - level - 1), m.shape[1]), device=dev,
                                  inputs=inputs(chan_level, mean=sm, m2=ss, starts=starts, levels=levels,
                                                level=level, nb=B, per=wp.int64(max(v.per, 1)), unit=unit))
                    merged[src] = (self._roots(("om", len(merged)), sm, starts, nbk),
                                   self._roots(("os", len(merged)), ss, starts, nbk))
                todo.append((key, "m", src, shape, v))
            else:
                c2, shape = _flat(v)
                sc = self._buf(("sc", key), c2.shape, wp.int64)
                wp.copy(sc, c2)
                for level in range(top):
                    wp.launch(sum_level, dim=(nbk, 1 << (top - level - 1), c2.shape[1]), device=dev,
                              inputs=inputs(sum_level, counts=sc, starts=starts, levels=levels, level=level))
                todo.append((key, "c", self._roots(("c", key), sc, starts, nbk), shape, None))
        host = {src: (a.numpy().copy(), b.numpy().copy()) for src, (a, b) in merged.items()}
        for key, kind, ref, shape, v in todo:
            if kind == "c":
                got[key] = ref.numpy().copy().reshape((nbk,) + shape[1:])
            else:
                mean, m2 = (h.reshape((nbk,) + shape[1:]) for h in host[ref])
                got[key] = (mean[v.sel], m2[v.sel], v)
        nodes = []
        for j, (i, L) in enumerate(blk):
            node = {}
            for key, val in got.items():
                if isinstance(val, tuple):
                    mean, m2, v = val
                    if key == "hist_frac":
                        n = 1 << L
                    else:
                        n = v.per * (min(B, (i + (1 << L)) * GRANULE) - i * GRANULE)
                    node[key] = Moments(np.full(mean.shape[1:], n, np.int64), mean[j], m2[j])
                else:
                    node[key] = val[j]
            nodes.append((L, node))
        std_host = {key: np.array(out.numpy().reshape((1,) + shape[1:])[sel][0]) for key, (out, shape, sel) in std.items()}
        return nodes, std_host


__all__ = ["Pending", "Premerger", "chan_level", "sum_level", "fractions", "std_max_part", "max_rows"]
