"""The batched ensemble runner: batches of realisations, merged in order, streamed to HDF5.

Realisations [0, R) are processed in batches of whole granules; each batch's
granule summaries are merged in realisation order, so the result does not
depend on the batch size.  After every batch the file at ``out`` is
replaced atomically by one holding the merged state and the number of
completed realisations (:class:`grainstress.io.hdf5.ResultsWriter`: only
what changed is rewritten, in a copy), so an interrupted run loses at most
the batch in flight and ``resume=True`` continues it to the same bits as an
uninterrupted run.
"""
from __future__ import annotations

import logging
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from grainstress.backends.contract import Premerge
from grainstress.io import hdf5
from grainstress.io.integrity import ROOT_ATTR
from grainstress.io.lock import writer_lock
from grainstress.io.verify import check as check_file
from grainstress.io.provenance import provenance, scene_hash
from grainstress.models.registry import make_kernel, resolve
from grainstress.models.registry import plan_from_scene
from grainstress.observables.granules import n_granules
from grainstress.observables.histogram import HIST_FRAC, add_granule_fractions
from grainstress.observables.moments import GRANULE, MergeTree
from grainstress.runners.guard import check_batch, check_premerged
from grainstress.results import Results
from grainstress.scene import Scene
from grainstress.runners.batching import auto_batch
from grainstress.runners.overlap import prefetched
from grainstress.runners.pacing import paced_ranges

log = logging.getLogger("grainstress")


def run(scene: Scene, out: str | Path | None = None, **options: Any) -> Results:
    """Run the ensemble of ``scene`` and return its :class:`~grainstress.results.Results`.

    Keywords: ``resume``, ``overwrite``, ``progress``, ``on_batch``, ``workers``, ``scheduler``,
    ``gpus``, ``security``, ``client``, ``dashboard``, ``quiet`` and dotted scene keys.  While it
    runs, ``out`` is locked (``OUT.lock``, :mod:`grainstress.io.lock`): a second run on the same
    path is refused at once and changes nothing.

    ``overrides`` are dotted scene keys (``**{"ensemble.realisations": 100}``;
    ``ensemble__realisations=100`` also works).  With ``out`` the results are
    written to that HDF5 file after every batch.  An existing file is an
    error unless ``resume`` (continue it; it must hold the same scene) or
    ``overwrite`` is given.  ``progress`` shows a bar (default: only on a
    terminal).

    Distributed (Dask): ``workers=N`` starts a loopback LocalCluster of N
    processes, ``gpus=True`` a LocalCUDACluster (one worker per GPU),
    ``scheduler="tls://host:port"`` joins a running cluster (with
    ``security``), and ``client`` uses a Client you made.  Results are the
    same bits for any number of workers.  ``dashboard`` starts the Dask
    dashboard of a cluster the run makes (on 127.0.0.1:8787; off by default);
    ``quiet`` keeps its logs to errors.
    """
    with writer_lock(out):
        return _run(scene, out, **options)


def _run(scene: Scene, out: str | Path | None = None, *, resume: bool = False, overwrite: bool = False,
         progress: bool | None = None, on_batch: Callable[[Results], None] | None = None,
         workers: int | None = None, scheduler: str | None = None, gpus: bool = False, security=None,
         client=None, dashboard: bool = False, quiet: bool = False, **overrides: Any) -> Results:
    if overrides:
        scene = scene.replace(**overrides)
    plan = plan_from_scene(scene)
    backend, device = resolve(scene)
    distributed = client is not None or bool(workers) or bool(scheduler) or gpus
    # The client never builds a kernel when workers do: no Warp/Taichi/CUDA initialised here.
    kernel = None if distributed else make_kernel(scene, plan)
    R = scene.ensemble.realisations
    batch = scene.ensemble.batch
    paced = batch == "auto" and not distributed     # one process: batches of ~2 s, so the progress moves
    if batch == "auto":
        batch = auto_batch(plan, kernel, R)
        log.info("ensemble.batch = auto -> %d realisations per batch%s", batch,
                 " at most, each sized to take ~2 s" if paced else "")
    batch = max(GRANULE, (batch // GRANULE) * GRANULE)  # whole granules: batch-size invariance

    tree, samples, fields, done, wall0 = MergeTree(), {}, {}, 0, 0.0
    out = Path(out) if out is not None else None
    if out is not None and out.exists():
        if resume:
            tree, samples, fields, done, wall0 = _resume_from(out, scene)
        elif not overwrite:
            raise FileExistsError(f"{out} exists; pass --resume to continue it or --overwrite to replace it")
    elif resume and out is not None:
        log.info("nothing to resume at %s; starting a new run", out)
    if out is not None:
        _check_writable(out)
    writer = hdf5.ResultsWriter(out) if out is not None else None
    _ask_premerge(kernel, tree)

    prov = provenance(scene, backend, device, plan.effects())
    scheme = getattr(getattr(kernel, "spec", None), "scheme", None)
    if isinstance(scheme, str):
        prov["kernel_scheme"] = scheme   # e.g. Warp's reg / tile / sweep / rows: the order of its float sums
    res = Results(scene, plan, tree.result() if tree.nodes else {}, done, samples, fields, prov,
                  str(out) if out else None, tree)
    t0 = time.perf_counter()
    bar = _Progress(R, done, enabled=sys.stderr.isatty() if progress is None else progress)
    # lazily: 2^32 realisations are 2^27 batches of 32; paced: at most ``batch`` each (runners/pacing.py)
    ranges = paced_ranges(done, R, batch) if paced else batch_ranges(done, R, batch)
    own_client = distributed and client is None
    if own_client:
        from grainstress.runners.distributed import make_client
        client = make_client(workers=workers, scheduler=scheduler, gpus=gpus, security=security,
                             dashboard=dashboard, quiet=quiet)
    if distributed:
        from grainstress.runners.distributed import ordered_batches
        source = ordered_batches(client, scene.to_toml(), ranges)
        prov["workers"] = len(client.scheduler_info().get("workers", {}))
    elif getattr(kernel, "overlap", False) and os.environ.get("GRAINSTRESS_OVERLAP", "1") != "0":
        # the next batch's kernel runs while this one is merged and written (runners/overlap.py)
        source = prefetched(lambda r0, r1: _quietly(kernel.run_batch, r0, r1), ranges)
    else:
        source = (_quietly(kernel.run_batch, r0, r1) for r0, r1 in ranges)
    try:
        with bar:
            for b in source:
                r0, r1 = b.r0, b.r1
                if b.nodes is not None:                 # merged on the device, in the tree's order
                    check_premerged(plan, b.nodes, b.std_max, r0, r1)
                    tree.extend(_tree_shaped(b.nodes, tree), n_granules(b.r1 - b.r0))
                else:
                    check_batch(plan, b.granules, r0, r1)   # before it is merged or written
                    tree.push(add_granule_fractions(b.granules, tree), n_granules(b.r1 - b.r0))
                state = tree.result()
                samples.update(b.samples)
                fields.update(b.fields)
                wall = wall0 + time.perf_counter() - t0
                res = Results(scene, plan, state, r1, samples, fields,
                              {**prov, "wall_time_s": wall, "realisations_completed": r1,
                               "batch_size": batch, "site_updates": r1 * plan.row_sites * plan.height},
                              str(out) if out else None, tree)
                if writer is not None:
                    writer.write(res)
                if on_batch is not None:
                    on_batch(res)
                bar.advance(r1 - r0)
    except KeyboardInterrupt:
        if out is not None:
            log.warning("interrupted: %s holds the %d completed realisations; --resume continues", out,
                        res.completed)
        raise
    finally:
        if not distributed:
            source.close()     # a batch computed ahead is dropped; its thread ends before the run returns
        if own_client:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    elapsed = time.perf_counter() - t0
    if writer is not None:
        log.debug("%s: %d full writes, %d in-place updates", out, writer.full_writes, writer.updates)
    res.provenance["run_summary"] = _summary(res, elapsed, done, backend, device)
    return res


def _ask_premerge(kernel, tree: MergeTree) -> None:
    """Ask a kernel that can (one with a ``premerge`` attribute: Warp's q-model and tensorial kernels) to
    merge each batch's granules on the device in the tree's order (:mod:`grainstress.backends.warp.premerge`:
    the same bits, and only the merged nodes cross to the host).  ``GRAINSTRESS_PREMERGE=0`` turns it off."""
    if kernel is None or not hasattr(kernel, "premerge") or os.environ.get("GRAINSTRESS_PREMERGE", "1") == "0":
        return
    kernel.premerge = Premerge(hist_frac=not (tree.nodes and HIST_FRAC not in tree.nodes[0][1]))


def _tree_shaped(nodes: list, tree: MergeTree) -> list:
    """Pre-merged nodes without ``hist_frac`` when the tree (resumed from an older file) has none."""
    if tree.nodes and HIST_FRAC not in tree.nodes[0][1]:
        return [(L, {k: v for k, v in node.items() if k != HIST_FRAC}) for L, node in nodes]
    return nodes


def batch_ranges(start: int, total: int, batch: int) -> Iterator[tuple[int, int]]:
    """The batches [r0, r1) of realisations start..total, generated one at a time."""
    for r0 in range(start, total, batch):
        yield r0, min(total, r0 + batch)


def _quietly(run_batch, r0: int, r1: int):
    """One batch with NumPy's floating-point warnings off: an overflow to inf or NaN is not a warning
    that scrolls past but an error, raised by the guard (:func:`grainstress.runners.guard.check_batch`)
    that every batch passes before it is merged."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        return run_batch(r0, r1)


def _summary(res: Results, elapsed: float, done_before: int, backend: str, device: str) -> str:
    n = res.completed - done_before
    rate = n / elapsed if elapsed > 0 else float("inf")
    sites = rate * res.plan.row_sites * res.plan.height
    return (f"{n} realisations (batches of {res.provenance.get('batch_size', '?')}) in {elapsed:.2f} s: {rate:.3g} realisations/s, {sites:.3g} site-updates/s "
            f"(backend {backend}, device {device})")


def _check_writable(out: Path) -> None:
    parent = out.resolve().parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise hdf5.ResultsFileError(f"cannot write results to {out}: {parent} {what}")
    probe = parent / f".{out.name}.probe"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise hdf5.ResultsFileError(f"cannot write results to {out}: {err.strerror or err}") from None


def _resume_from(out: Path, scene: Scene):
    """The state to continue from, once the file passes every invariant and checksum
    (:func:`grainstress.io.verify.check`) and holds this very scene."""
    raw = hdf5.read_raw(out)
    stored = check_file(raw, out, plan_from_scene)
    if scene_hash(raw["scene_toml"]) != scene_hash(scene.to_toml()):
        raise hdf5.ResultsFileError(f"{out} holds another scene ({stored.name!r}); refusing to resume it with "
                                    f"{scene.name!r}")
    done = raw["attrs"]["realisations_completed"]
    tree = MergeTree(raw["tree_nodes"], -(-done // GRANULE))
    wall = raw["attrs"].get("wall_time_s", 0.0)
    return tree, raw["samples"], raw["fields"], done, float(wall) if isinstance(wall, (int, float)) else 0.0


def open_results(path: str | Path) -> Results:
    """Read a results file back into a :class:`~grainstress.results.Results`, once it passes every invariant
    and checksum (:func:`grainstress.io.verify.check`; a ResultsFileError names what failed)."""
    raw = hdf5.read_raw(path)
    scene = check_file(raw, path, plan_from_scene)
    attrs = raw["attrs"]
    prov = {k: v for k, v in attrs.items() if k not in ("format", "layout_version", ROOT_ATTR)}
    done = int(attrs.get("realisations_completed", 0))
    return Results(scene, plan_from_scene(scene), raw["state"], done, raw["samples"], raw["fields"], prov,
                   str(path), MergeTree(raw["tree_nodes"], -(-done // GRANULE)))


def _rate_column_class():
    from rich.progress import ProgressColumn
    from rich.text import Text

    class RateColumn(ProgressColumn):
        """Realisations per second."""

        def render(self, task):
            return Text(f"{task.speed:.3g} real./s" if task.speed else "– real./s")

    return RateColumn


def _RateColumn():
    return _rate_column_class()()


class _Progress:
    """A rich progress bar (done, rate, ETA) on a terminal; silent otherwise."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.enabled = enabled and done < total
        self.total, self.done = total, done

    def __enter__(self):
        if self.enabled:
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TaskProgressColumn,
                                       TextColumn, TimeRemainingColumn)
            self._p = Progress(TextColumn("realisations"), BarColumn(), MofNCompleteColumn(),
                               TaskProgressColumn(), _RateColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                               transient=False)
            self._p.__enter__()
            self._task = self._p.add_task("run", total=self.total, completed=self.done)
        return self

    def advance(self, n: int):
        if self.enabled:
            self._p.advance(self._task, n)

    def __exit__(self, *exc):
        if self.enabled:
            self._p.__exit__(*exc)
        return False
