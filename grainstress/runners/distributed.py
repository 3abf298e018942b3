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

import itertools
import logging
from typing import Iterable, Iterator

import dask
import numpy as np

log = logging.getLogger("grainstress")

_KERNELS: dict[str, object] = {}


def batch_task(scene_toml: str, r0: int, r1: int):
    """Run realisations [r0, r1) of the scene on this worker (kernel cached per scene)."""
    from grainstress.models.registry import make_kernel
    from grainstress.scene import Scene

    kernel = _KERNELS.get(scene_toml)
    if kernel is None:
        kernel = _KERNELS[scene_toml] = make_kernel(Scene.from_toml_text(scene_toml))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        return kernel.run_batch(r0, r1)      # non-finite values are the client's guard's to report


def make_client(workers: int | None = None, scheduler: str | None = None, gpus: bool = False,
                security=None, threads_per_worker: int = 1, dashboard: bool = False, quiet: bool = False):
    """A Dask client: a loopback LocalCluster of ``workers`` processes, a LocalCUDACluster
    (one worker per GPU) with ``gpus``, or a connection to ``scheduler``.

    A cluster made here serves no dashboard unless ``dashboard`` (then on 127.0.0.1:8787): Dask's
    scheduler always opens its HTTP server, on 8787 when asked for none, so it gets no routes and a
    free loopback port instead (and so do the workers' servers).  ``quiet`` keeps the cluster's
    logs and this process's Dask logs to errors.  A ``scheduler`` address is probed first
    (:func:`probe_scheduler`), so that one where no Dask scheduler answers gives a clear error.
    """
    from distributed import Client, LocalCluster

    level = logging.ERROR if quiet else logging.WARNING
    if quiet:                         # otherwise the CLI's handlers decide (INFO with --verbose)
        for name in ("distributed", "dask_cuda", "tornado"):
            logging.getLogger(name).setLevel(level)
    if scheduler:
        probe_scheduler(scheduler, security)
        try:
            return Client(scheduler, security=security, timeout=PROBE_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError, MemoryError) as err:
            raise RuntimeError(f"--scheduler {scheduler}: cannot join it ({type(err).__name__}: {err})") from None
    with dask.config.set(_http_config(dashboard)):
        if gpus:
            try:
                from dask_cuda import LocalCUDACluster
            except ImportError as err:
                raise RuntimeError("--gpus needs dask-cuda (pip install dask-cuda)") from err
            return Client(LocalCUDACluster(ip="127.0.0.1", threads_per_worker=threads_per_worker,
                                           silence_logs=level, **_dashboard_options(dashboard)))
        cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=threads_per_worker, processes=True,
                               host="127.0.0.1", silence_logs=level, **_dashboard_options(dashboard))
    return Client(cluster)


DASHBOARD = "127.0.0.1:8787"
PROBE_TIMEOUT_S = 10


def _dashboard_options(dashboard: bool) -> dict:
    """LocalCluster keywords: the dashboard on 127.0.0.1:8787, or none (``dashboard=False``: not even the
    page that asks for bokeh) and the HTTP server on a free loopback port."""
    if dashboard:
        return {"dashboard_address": DASHBOARD}
    return {"dashboard_address": "127.0.0.1:0", "scheduler_kwargs": {"dashboard": False}}


def _http_config(dashboard: bool) -> dict:
    """Dask configuration for the HTTP servers of a cluster made here: Dask's own routes with the
    dashboard, none without (the server still listens, on a free loopback port, serving only 404s)."""
    if dashboard:
        return {}
    return {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}


def probe_scheduler(address: str, security=None, timeout: float = PROBE_TIMEOUT_S) -> None:
    """Raise a RuntimeError unless a Dask scheduler completes Dask's handshake at ``address`` within
    ``timeout`` seconds (an HTTP server, for one, never answers it, and Client would wait forever; a
    server that answers with other bytes made Dask try to allocate exabytes)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    try:
        protocol, location = parse_address(address)
        get_backend(protocol)                 # a scheme Dask knows
        if protocol in ("tcp", "tls"):
            parse_host_port(location)
    except ValueError as err:
        raise RuntimeError(f"--scheduler {address}: not a scheduler address, e.g. tcp://host:8786 or "
                           f"tls://host:8786 ({err})") from None
    kwargs = security.get_connection_args("client") if security is not None else {}

    async def handshake():
        comm = await connect(address, timeout=timeout / 2, **kwargs)
        await comm.close()

    def attempt():
        asyncio.run(asyncio.wait_for(handshake(), timeout))

    with ThreadPoolExecutor(1) as pool:         # its own event loop, even under a running one
        try:
            pool.submit(attempt).result()
        except (OSError, TimeoutError, asyncio.TimeoutError) as err:
            raise RuntimeError(f"--scheduler {address}: no Dask scheduler answers there within {timeout:g} s "
                               f"({type(err).__name__}{': ' + str(err) if str(err) else ''})") from None
        except (ValueError, TypeError, MemoryError, EOFError) as err:
            raise RuntimeError(f"--scheduler {address}: the server there does not speak Dask's protocol "
                               f"({type(err).__name__}: {str(err)[:200]})") from None


def ordered_batches(client, scene_toml: str, ranges: Iterable[tuple[int, int]],
                    in_flight: int | None = None) -> Iterator:
    """Submit the batches and yield their results in realisation order.

    ``ranges`` is consumed lazily (it may be a generator of 2^27 batches); at most ``in_flight``
    batches (default: 2 per worker) are outstanding, so a long run holds neither every range nor
    every result in memory.
    """
    from distributed import as_completed

    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    in_flight = in_flight or 2 * n_workers
    pending = iter(ranges)
    first = next(pending, None)
    if first is None:
        return
    pending = itertools.chain([first], pending)
    futures = {}
    ac = as_completed()

    def submit() -> bool:
        nxt = next(pending, None)
        if nxt is None:
            return False
        r0, r1 = nxt
        # pure=False: two runs of one range must both execute; retries reschedule lost batches
        fut = client.submit(batch_task, scene_toml, r0, r1, key=f"grainstress-batch-{r0}-{r1}-{id(ac)}",
                            pure=False, retries=3)
        futures[fut.key] = r0
        ac.add(fut)
        return True

    for _ in range(in_flight):
        if not submit():
            break
    ready, next_r0 = {}, first[0]
    for fut in ac:
        res = fut.result()
        ready[res.r0] = res
        del futures[fut.key]
        fut.release()
        while next_r0 in ready:
            out = ready.pop(next_r0)
            next_r0 = out.r1
            yield out
        submit()
