"""Taichi bindings of the formulae's free names, and the formulae bound to them.

Each bound copy is wrapped in ``ti.func``, so a formula is inlined into the
kernels exactly as written in :mod:`grainstress.formulae` (Taichi parses the
source and resolves the free names through the copy's globals).
``real`` is ``ti.f32`` or ``ti.f64``; the observables are bound in float64,
as in the NumPy reference (:mod:`grainstress.backends.numpy.observe`).
"""
from __future__ import annotations

from functools import lru_cache

import taichi as ti

from grainstress.formulae import lattice, observe, philox, qsplit, uniform
from grainstress.formulae.bind import bind_modules
from grainstress.backends.precision import Precision


@ti.func
def _floor_int(x):
    return ti.cast(ti.floor(x), ti.i32)


def _on_cuda() -> bool:
    return ti.lang.impl.current_cfg().arch == ti.cuda


@ti.func
def _lo32(p, a, b):
    """The low word of the product p = a·b: on CUDA a·b again in 32 bits (:mod:`grainstress.formulae.philox`
    says why not ``u32(p)`` there); on a CPU p truncated, since x86's one 64-bit multiply gives both words
    and a second, 32-bit one made the CPU kernels slower (benchmarks/RESULTS.md §0, eleventh session)."""
    r = ti.cast(p, ti.u32)
    if ti.static(_on_cuda()):
        r = ti.cast(a, ti.u32) * ti.cast(b, ti.u32)
    return r


def real_type(precision: str):
    return ti.f32 if Precision(precision).single else ti.f64


def namespace(precision: str = "float64") -> dict:
    return {
        "u32": ti.u32,
        "u64": ti.u64,
        "lo32": _lo32,
        "real": real_type(precision),
        "log": ti.log,
        "exp": ti.exp,
        "select": ti.select,
        "minimum": ti.min,
        "floor_int": _floor_int,
    }


@lru_cache(maxsize=None)
def physics(precision: str):
    """philox, uniform, qsplit and lattice formulae as ``ti.func`` in ``precision``."""
    return bind_modules([philox, uniform, qsplit, lattice], namespace(precision), wrap=ti.func)


@lru_cache(maxsize=None)
def observers():
    """observe and lattice formulae as ``ti.func`` in float64."""
    return bind_modules([observe, lattice], namespace("float64"), wrap=ti.func)
