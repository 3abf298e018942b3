"""The timing loop every benchmark shares: best wall time of a call over a few repeats."""
from __future__ import annotations

import time


def best_of(fn, repeat: int) -> float:
    """Smallest wall time (s) of ``fn()`` over ``repeat`` calls.  No warm-up: the caller makes the
    compiling/allocating first call, and ``fn`` waits for its device work (synchronises) itself."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
