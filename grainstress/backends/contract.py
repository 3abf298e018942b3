"""The kernel contract: what every model's kernel on every backend provides, and what it returns.

A kernel is built from a frozen plan (``models/<model>/plan.py``) and runs batches of realisations.
The runner (:mod:`grainstress.runners.ensemble`) relies on nothing else:

* ``Kernel(plan)`` (NumPy) or ``Kernel(plan, device="cpu" | "cuda")`` (Warp, Taichi);
* ``kernel.run_batch(r0, r1) -> BatchResult``: realisations [r0, r1), r0 a multiple of ``GRANULE``;
* ``kernel.batch_budget_bytes``: the working-set budget the runner sizes batches from;
* ``kernel.plan``: the plan it is specialised on.

The limits every backend shares are here too, so that no backend imports another to learn them.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from grainstress.observables.moments import GRANULE

MAX_FIELDS = 64
"""Full fields (``observe.fields``) are kept for the first ``MAX_FIELDS`` realisations only."""

NUMPY_BUDGET_BYTES = 96 << 20
"""Working-set budget of one NumPy batch: the reference holds about (N + 6) rows of (batch, width)
per channel at once.  Compiled backends report their own budget as ``kernel.batch_budget_bytes``."""

REGISTER_ROW_VALUES = {"float32": 64, "float64": 32}
"""Widest q-model row a GPU thread keeps in registers (Warp's REG, Taichi's ``reg``), in values of row
state per precision: W, or 2W with a response, must fit the 255 32-bit registers of a thread beside the
ring, the Philox words and the observers; wider rows spill to local memory (measured on Warp,
benchmarks/RESULTS.md)."""


@dataclass
class BatchResult:
    """What one batch of realisations [r0, r1) produced.

    ``granules``: per-granule summaries (one per ``GRANULE`` realisations), in realisation order
    (merge them with :func:`grainstress.observables.moments.fold`); ``samples``/``fields``: rows of
    single realisations, keyed by realisation index; ``rng_calls``: Philox evaluations made.

    A kernel asked to pre-merge (``kernel.premerge = Premerge(...)``, see :class:`Premerge`) returns
    ``granules = None`` and ``nodes`` instead: the batch's aligned blocks of granules
    (:func:`grainstress.observables.moments.blocks`), each merged as the runner's MergeTree would merge
    it, as ``(level, summary)`` for :meth:`MergeTree.extend`; ``std_max``: for the keys the request
    names, the element-wise maximum over the batch's granules of sqrt(max(M2, 0) / max(n, 1)) (what
    the runner's guard checks per granule).
    """

    r0: int
    r1: int
    granules: list[dict] | None
    samples: dict[int, np.ndarray] = field(default_factory=dict)
    fields: dict[int, np.ndarray] = field(default_factory=dict)
    rng_calls: int = 0
    nodes: list | None = None
    std_max: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Premerge:
    """A runner's request that a kernel merge its granule summaries before they leave the device.

    ``hist_frac``: add the per-granule histogram fractions (``observables.histogram``) to the nodes when
    the batch has ``hist_counts``; ``std_max``: the keys whose per-granule standard deviation the guard
    needs (``BatchResult.std_max``).  Kernels that cannot pre-merge have no ``premerge`` attribute (or
    ignore it) and keep returning ``granules``.
    """

    hist_frac: bool = True
    std_max: tuple[str, ...] = ("profile", "hist_u")


@runtime_checkable
class Kernel(Protocol):
    """A model's kernel on one backend, specialised on one plan."""

    plan: object
    batch_budget_bytes: int

    def run_batch(self, r0: int, r1: int) -> BatchResult: ...


__all__ = ["BatchResult", "Premerge", "Kernel", "MAX_FIELDS", "NUMPY_BUDGET_BYTES", "GRANULE"]
