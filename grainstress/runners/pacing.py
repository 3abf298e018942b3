"""Batch sizes that keep the progress bar moving: with ``ensemble.batch = "auto"`` a run on one process
is not one lone batch (the bar jumping from 0 to 100 %), but batches that each take about
:data:`TARGET_S` seconds.

The memory bound of :func:`grainstress.runners.batching.auto_batch` stays the largest batch.  The
first batch is a sixteenth of the run (it also pays for compiling the kernels); each later one is
sized from the rate the one before it ran at (kernel, merge and file update together), in whole
granules.  The partition never changes the results: granules are merged in realisation order
whatever the batches (``tests/test_results_io.py``: batch-size invariance, bit for bit).

>>> import itertools
>>> quick = itertools.count(0.0, 0.25).__next__     # every batch takes 0.25 s: sizes grow to the cap
>>> list(paced_ranges(0, 4096, 4096, clock=quick))
[(0, 256), (256, 2304), (2304, 4096)]
>>> slow = itertools.count(0.0, 4.0).__next__       # 4 s each: halved to about 2 s
>>> [r1 - r0 for r0, r1 in paced_ranges(0, 1024, 4096, clock=slow)][:4]
[64, 32, 32, 32]
"""
from __future__ import annotations

import time
from typing import Callable, Iterator

from grainstress.observables.moments import GRANULE

TARGET_S = 2.0          # seconds per batch the sizes aim at
FIRST_SHARE = 16        # the first batch is this fraction of the run (at least one granule)


def _granules(n: float) -> int:
    return max(GRANULE, int(n) // GRANULE * GRANULE)


def paced_ranges(start: int, total: int, cap: int, target_s: float = TARGET_S,
                 clock: Callable[[], float] = time.perf_counter) -> Iterator[tuple[int, int]]:
    """The batches [r0, r1) of realisations start..total, at most ``cap`` each, each sized to take about
    ``target_s`` at the rate measured on the batch before it: the time from handing a range out to being
    asked for the next one (the consumer runs, merges and writes the batch in between)."""
    size = min(_granules(cap), _granules((total - start) / FIRST_SHARE))
    r0 = start
    while r0 < total:
        r1 = min(total, r0 + size)
        t = clock()
        yield r0, r1
        elapsed = clock() - t
        if elapsed > 0:
            size = min(_granules(cap), _granules((r1 - r0) * target_s / elapsed))
        r0 = r1
