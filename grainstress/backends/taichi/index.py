"""Memory layout of the per-realisation buffers: realisation index first or last.

Kernels index every per-realisation buffer logically as ``buf[b, ...]``
through these helpers.  On the CPU a realisation's rows are contiguous
(``b`` first: one thread sweeps one realisation in its own cache lines); on
CUDA the sweep design puts ``b`` last, so that neighbouring threads
(neighbouring realisations) read neighbouring addresses.

The state ``S`` (b, ch, parity, i) and the leg amounts ``T`` (b, ch, k, p),
read and written in the innermost loops, are stored flat: one dimension
(b first, offsets from the static sizes) or two (offset, b).  An
n-dimensional ndarray index costs a reload of its shape after every store
(LLVM cannot prove that a store does not alias the kernel's argument
buffer); a flat index with compile-time strides costs one add.
"""
from __future__ import annotations

import types

import taichi as ti


def flat_index(b_last: bool, rows: int, W: int):
    """``ti.func(b, row, i)``: the index of element (row, i) of realisation b in a flat buffer of
    ``rows`` rows of W per realisation: ``b·rows·W + row·W + i`` (b first) or ``[row·W + i, b]``."""
    STRIDE = rows * W

    @ti.func
    def at(b, row, i):
        off = row * W + i
        if ti.static(b_last):
            return ti.Vector([off, b])
        else:
            return b * STRIDE + off

    return at


def state_index(b_last: bool, CH: int, W: int):
    """``ti.func(b, ch, par, i)``: the index of the state ``S`` (b, ch, parity, i), stored flat."""
    at = flat_index(b_last, CH * 2, W)

    @ti.func
    def s(b, ch, par, i):
        return at(b, ch * 2 + par, i)

    return s


def make_index(b_last: bool, CH: int = 1, N: int = 2, W: int = 1) -> types.SimpleNamespace:
    s = state_index(b_last, CH, W)
    t_at = flat_index(b_last, CH * N, W)

    @ti.func
    def t(b, ch, k, p):
        return t_at(b, ch * N + k, p)

    @ti.func
    def ix2(b, a):
        if ti.static(b_last):
            return ti.Vector([a, b])
        else:
            return ti.Vector([b, a])

    @ti.func
    def ix3(b, a, c):
        if ti.static(b_last):
            return ti.Vector([a, c, b])
        else:
            return ti.Vector([b, a, c])

    @ti.func
    def ix4(b, a, c, d):
        if ti.static(b_last):
            return ti.Vector([a, c, d, b])
        else:
            return ti.Vector([b, a, c, d])

    return types.SimpleNamespace(ix2=ix2, ix3=ix3, ix4=ix4, s=s, t=t, b_last=b_last,
                                 state_ndim=2 if b_last else 1)


def shape(b_last: bool, nb: int, *rest: int) -> tuple:
    """The stored shape of a logical (nb, *rest) buffer."""
    return (*rest, nb) if b_last else (nb, *rest)


def flat_shape(b_last: bool, nb: int, *rest: int) -> tuple:
    """The stored shape of the flat state buffers S and T (see the module docstring)."""
    size = 1
    for r in rest:
        size *= r
    return (size, nb) if b_last else (nb * size,)
