"""Compiled programs of the Taichi kernels: the kernel designs, their work distribution, and a cache
of programs keyed on the plan with its seed cleared (the seed is a launch argument, Philox key word 0,
not a specialisation, so scenes that differ only in their seed share compiled kernels).

Shared by every model's Taichi kernel (``models/<model>/taichi/``).
"""
from __future__ import annotations

import dataclasses
import types
from collections import OrderedDict

DESIGNS = ("sweep", "rows")
CPU_GRAIN = 1        # realisations per CPU work item of the sweep (each is a whole silo)
CUDA_BLOCK = 128     # threads per CUDA block of the sweep
TASK_ITEMS = 512     # Taichi's smallest CPU task (iterations)


class ProgramCache:
    """The ``size`` most recently used programs, keyed by (plan with its seed cleared, *rest).

    Shared by the q-model (:func:`program`) and the tensorial models
    (:func:`.tensorial_sweep.tprogram`), one cache each.
    """

    def __init__(self, build, size: int = 32):
        self.build, self.size = build, size   # build(plan without seed, *rest) -> program
        self._progs: "OrderedDict[tuple, types.SimpleNamespace]" = OrderedDict()

    def get(self, plan, *rest) -> types.SimpleNamespace:
        key = (dataclasses.replace(plan, seed=0), *rest)
        prog = self._progs.get(key)
        if prog is None:
            prog = self.build(*key)
            self._progs[key] = prog
            while len(self._progs) > self.size:
                self._progs.popitem(last=False)
        else:
            self._progs.move_to_end(key)
        return prog


def check_design(design: str, what: str = "Taichi kernel design", designs: tuple = DESIGNS) -> None:
    if design not in designs:
        raise ValueError(f"unknown {what} {design!r}; choose from {designs}")


def b_last(device: str, design: str) -> bool:
    """Realisation index last (coalesced per-thread rows) for the CUDA sweeps only (``sweep``, and the
    q-model's ``reg``, a sweep with its row in registers)."""
    return device == "cuda" and design in ("sweep", "reg")


def spread_for(n_items: int, threads: int, device: str) -> int:
    """Iterations per work item, so that ``n_items`` items fill ``threads`` threads."""
    if device != "cpu" or n_items >= 4 * TASK_ITEMS * threads:
        return 1
    return max(1, min(TASK_ITEMS, (2**31 - 1) // max(n_items, 1)))
