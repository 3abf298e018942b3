"""Batches of realisations as Dask tasks.

Each task is ``(scene TOML, r0, r1)``: the worker builds (and caches) the
kernel itself, so Warp, Taichi and CUDA are initialised in the workers,
never in the client.  Seeds are never shared or split: every random number
is keyed by (seed, realisation) and indexed by (row, column, draw), so a
batch gives the same bits on any worker.  The client merges batch results
strictly in realisation order (a reorder buffer holds batches that finish
early) and is the only process that writes the results file.  A batch lost
with its worker is recomputed by Dask; since it is merged exactly once, in
order, nothing is lost or counted twice.

Security: a LocalCluster listens on 127.0.0.1 only; to join a remote
scheduler over TLS pass ``tls://`` addresses and a
:class:`distributed.security.Security` (see the README).
"""
from __future__ import annotations

import logging
from typing import Iterator

log = logging.getLogger("grainstress")

_KERNELS: dict[str, object] = {}


def batch_task(scene_toml: str, r0: int, r1: int):
    """Run realisations [r0, r1) of the scene on this worker (kernel cached per scene)."""
    from grainstress.models.registry import make_kernel
    from grainstress.scene import Scene

    kernel = _KERNELS.get(scene_toml)
    if kernel is None:
        kernel = _KERNELS[scene_toml] = make_kernel(Scene.from_toml_text(scene_toml))
    return kernel.run_batch(r0, r1)


def make_client(workers: int | None = None, scheduler: str | None = None, gpus: bool = False,
                security=None, threads_per_worker: int = 1):
    """A Dask client: a loopback LocalCluster of ``workers`` processes, a LocalCUDACluster
    (one worker per GPU) with ``gpus``, or a connection to ``scheduler``."""
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, security=security)
    if gpus:
        try:
            from dask_cuda import LocalCUDACluster
        except ImportError as err:
            raise RuntimeError("--gpus needs dask-cuda (pip install dask-cuda)") from err
        return Client(LocalCUDACluster(ip="127.0.0.1", threads_per_worker=threads_per_worker))
    cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=threads_per_worker, processes=True,
                           host="127.0.0.1", dashboard_address=None, silence_logs=logging.WARNING)
    return Client(cluster)


def ordered_batches(client, scene_toml: str, ranges: list[tuple[int, int]],
                    in_flight: int | None = None) -> Iterator:
    """Submit the batches and yield their results in realisation order.

    At most ``in_flight`` batches (default: 2 per worker) are outstanding, so a
    long run does not hold every result in memory.
    """
    from distributed import as_completed

    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    in_flight = in_flight or 2 * n_workers
    pending = list(ranges)
    futures = {}
    ac = as_completed()

    def submit():
        r0, r1 = pending.pop(0)
        # pure=False: two runs of one range must both execute; retries reschedule lost batches
        fut = client.submit(batch_task, scene_toml, r0, r1, key=f"grainstress-batch-{r0}-{r1}-{id(ac)}",
                            pure=False, retries=3)
        futures[fut.key] = r0
        ac.add(fut)

    for _ in range(min(in_flight, len(pending))):
        submit()
    ready, next_r0 = {}, ranges[0][0] if ranges else 0
    for fut in ac:
        res = fut.result()
        ready[res.r0] = res
        del futures[fut.key]
        fut.release()
        while next_r0 in ready:
            out = ready.pop(next_r0)
            next_r0 = out.r1
            yield out
        if pending:
            submit()
