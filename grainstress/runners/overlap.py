"""Batches computed one ahead of the host: the kernel of batch k + 1 runs while batch k is merged and written.

:func:`prefetched` runs a kernel's batches on one background thread and hands them to the caller, in
order, through a bounded queue.  The caller's thread keeps everything else: the guard, the merge
tree, the file update, ``on_batch`` and the progress bar, so Ctrl-C (delivered to the main thread),
a callback that raises, and the file's crash safety (each update is a copy renamed atomically) are
what they were without the thread; a batch computed ahead and never merged is dropped, as the batch
in flight always was.  An exception raised by the kernel reaches the caller at that batch's place
in the order (after every earlier batch has been merged and written).

Only kernels that may run on another thread than the one that built them use it (``kernel.overlap``:
Warp's kernels, whose CPU launches release the GIL and whose CUDA launches name their device);
Taichi's runtime is left on the thread that initialised it.
"""
from __future__ import annotations

import queue
import threading
from typing import Callable, Iterable, Iterator

_END = object()


def prefetched(make: Callable[[int, int], object], ranges: Iterable[tuple[int, int]], depth: int = 1) -> Iterator:
    """``make(r0, r1)`` for each range, computed on a worker thread at most ``depth`` + 1 batches ahead
    of the consumer; yields the results in order and re-raises the worker's exception in its place.

    Closing the generator (the consumer stops, raises or is interrupted) stops the worker after the
    batch it is computing and waits for it, so no kernel outlives the run.
    """
    q: queue.Queue = queue.Queue(maxsize=max(1, depth))
    stop = threading.Event()

    def work():
        try:
            for r0, r1 in ranges:
                if stop.is_set():
                    return
                item = (True, make(r0, r1))
                while not stop.is_set():
                    try:
                        q.put(item, timeout=0.1)
                        break
                    except queue.Full:
                        continue
        except BaseException as err:    # noqa: BLE001 - handed to the consumer, raised there
            item = (False, err)
            while not stop.is_set():
                try:
                    q.put(item, timeout=0.1)
                    return
                except queue.Full:
                    continue
            return
        while not stop.is_set():
            try:
                q.put((True, _END), timeout=0.1)
                return
            except queue.Full:
                continue

    t = threading.Thread(target=work, name="grainstress-batches", daemon=True)
    t.start()
    try:
        while True:
            ok, item = q.get()
            if not ok:
                raise item
            if item is _END:
                return
            yield item
    finally:
        stop.set()
        t.join()


__all__ = ["prefetched"]
