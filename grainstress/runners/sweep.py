"""Parameter sweeps: one scene run at every point of a grid of swept keys, into one file.

:func:`sweep` runs every point of the outer product of the axes
(:mod:`grainstress.runners.sweep_grid`) through the ensemble runner
(:func:`grainstress.runners.ensemble.run`, with Dask when asked: one client
serves every point) and stacks the points' datasets
(:mod:`grainstress.runners.sweep_stack`) into one
``xarray.Dataset`` whose first dimensions are the swept keys, named by their
dotted key (``ds.sel({"model.p.p_max": 0.5})``).  At a point, every variable
holds the same bits as a run of that point's scene alone.

The file ``OUT`` (HDF5, netCDF-4 layout: ``xarray.open_dataset(OUT,
engine="h5netcdf")`` or :func:`open_sweep`) holds, besides the stacked
variables:

* ``point_done`` (swept dims, bool): which points are in; the others are NaN
  (integer variables are then stored as floats) until the sweep completes;
* ``scene_toml`` (swept dims, string): each point's resolved scene;
* ``point_NAME`` (swept dims): each provenance attribute that differs between
  points (``point_wall_time_s``, ``point_scene_sha256``, ...); attributes shared
  by every point stay root attributes;
* root attributes ``format`` = ``grainstress-sweep``, ``sweep_version``,
  ``sweep_keys``, ``base_scene_toml`` / ``base_scene_sha256`` (the scene
  before sweeping), ``points``, ``points_completed``.

Resume.  While it runs, each point's ensemble lives in its own results file
``OUT.parts/point-NNNN.h5``, written after every batch by the runner, and
``OUT`` is rewritten (atomically, through ``OUT.partial``) after a point, at most
every ``WRITE_EVERY_S`` = 2 s, and when the sweep stops (Ctrl-C, an error).
An interrupted sweep (Ctrl-C, ``kill -9``) loses at most the batch in flight:
``resume=True`` (``--resume``) skips the finished points, continues the
interrupted one from its file, and ends with the same bits as an
uninterrupted sweep.  When the last point is in, ``OUT`` is written whole
and ``OUT.parts`` is removed.  Points whose coordinates differ (a sweep of
``silo.height`` changes ``depth``) are aligned by an outer join, NaN where a
point has no value.
"""
from __future__ import annotations

import json
import logging
import shutil
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np
import xarray as xr

from grainstress.io.provenance import scene_hash
from grainstress.io.sweep_file import read_header, write_dataset
from grainstress.runners.ensemble import open_results, run
from grainstress.runners.sweep_grid import Axis, SweepError, grid, make_axes
from grainstress.runners.sweep_stack import FORMAT, stack
from grainstress.scene import Scene

log = logging.getLogger("grainstress")

WRITE_EVERY_S = 2.0                        # OUT is rewritten after a point at most this often (and on exit)
PARTS_MARKER = "grainstress-sweep-parts"   # the file that marks OUT.parts as this module's to delete

__all__ = ["sweep", "open_sweep", "stack", "Axis", "SweepError"]


def sweep(scene: Scene, vary: Mapping[str, Any] | Iterable[Axis], out: str | Path | None = None, *, resume: bool = False,
          overwrite: bool = False, progress: bool | None = None,
          on_point: Callable[[int, int, dict], None] | None = None,
          on_batch: Callable[[Any], None] | None = None, workers: int | None = None,
          scheduler: str | None = None, gpus: bool = False, security=None, client=None,
          **overrides: Any) -> xr.Dataset:
    """Run ``scene`` at every point of the grid ``vary`` and return the stacked ``xarray.Dataset``.

    ``vary`` maps dotted scene keys to ``"START:STOP:N"``, ``"[a, b, ...]"`` or
    a sequence of values; the grid is their outer product, the last key
    varying fastest.  ``overrides`` (dotted keys) change the scene first.
    With ``out`` the sweep is written to that file (see the module
    docstring), which must not exist unless ``resume`` or ``overwrite``.
    ``on_point(i, n, {key: value})`` is called before point i of n runs, and
    ``on_batch(results)`` after every batch of every point (as for :func:`grainstress.run`).
    ``workers``, ``scheduler``, ``gpus``, ``security``, ``client``: as for
    :func:`grainstress.run`; one Dask client serves every point.
    """
    if overrides:
        scene = scene.replace(**overrides)
    axes = make_axes(vary)
    points = grid(scene, axes)
    store = _Store(Path(out), scene, axes) if out is not None else None
    if store is not None:
        finished = store.prepare(resume, overwrite)
        if finished is not None:
            return finished
    own = client is None and (bool(workers) or bool(scheduler) or gpus)
    if own:
        from grainstress.runners.distributed import make_client
        client = make_client(workers=workers, scheduler=scheduler, gpus=gpus, security=security)
    done: list[xr.Dataset | None] = [None] * len(points)
    scenes = [s for _, s in points]
    try:
        for i, (values, sc) in enumerate(points):
            where = dict(zip((a.key for a in axes), values))
            if on_point is not None:
                on_point(i, len(points), where)
            log.info("sweep point %d/%d: %s", i + 1, len(points), where)
            if store is None:
                done[i] = run(sc, progress=progress, client=client, on_batch=on_batch).dataset
                continue
            done[i] = _point(sc, store.part(i), progress, client, on_batch)
            store.dirty = True
            if i + 1 < len(points) and time.monotonic() - store.written >= WRITE_EVERY_S:
                store.write(stack(done, axes, scenes, scene))
    except BaseException:
        if store is not None and store.dirty:     # OUT shows every finished point (the parts keep them anyway)
            store.write(stack(done, axes, scenes, scene))
        raise
    finally:
        if own:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None:
                cluster.close()
    ds = stack(done, axes, scenes, scene)
    if store is not None:
        store.write(ds)
        store.remove_parts()
    return ds


def _point(sc: Scene, part: Path, progress, client, on_batch) -> xr.Dataset:
    """The dataset of one point, from its results file: run (or continued) unless it is complete."""
    if part.is_file():
        res = open_results(part)
        if res.completed >= sc.ensemble.realisations:
            return res.dataset
    run(sc, part, resume=True, progress=progress, client=client, on_batch=on_batch)
    return open_results(part).dataset


def open_sweep(path: str | Path) -> xr.Dataset:
    """Read a sweep file written by :func:`sweep` (loaded into memory; the file is closed)."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"no sweep file at {path}")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as f:
            ds = f.load()
    except (OSError, ValueError) as err:
        raise SweepError(f"{path} is not a readable sweep file (corrupt or truncated?): {err}") from None
    if ds.attrs.get("format") != FORMAT:
        raise SweepError(f"{path} is not a grainstress sweep file (format {ds.attrs.get('format')!r})")
    ds.attrs = {k: v.tolist() if isinstance(v, (np.ndarray, np.generic)) else v for k, v in ds.attrs.items()}
    if isinstance(ds.attrs.get("sweep_keys"), str):      # netCDF readers give a 1-element array as a scalar
        ds.attrs["sweep_keys"] = [ds.attrs["sweep_keys"]]
    return ds


class _Store:
    """``OUT`` and its folder of per-point results files ``OUT.parts``."""

    def __init__(self, out: Path, scene: Scene, axes: list[Axis]):
        self.out, self.scene, self.axes = out, scene, axes
        self.parts = out.with_name(out.name + ".parts")
        self.dirty = False                  # finished points not yet in OUT
        self.written = -float("inf")        # time.monotonic() of the last write

    def part(self, i: int) -> Path:
        return self.parts / f"point-{i:04d}.h5"

    def prepare(self, resume: bool, overwrite: bool) -> xr.Dataset | None:
        """Check OUT against this sweep; the finished Dataset when ``resume`` finds OUT complete."""
        parent = self.out.resolve().parent
        if not parent.is_dir():
            raise SweepError(f"cannot write the sweep to {self.out}: {parent} does not exist")
        exists = self.out.exists() or self.parts.exists()
        if exists and not (resume or overwrite):
            raise FileExistsError(f"{self.out} exists; pass --resume to continue it or --overwrite to replace it")
        if exists and not resume:
            self.remove_parts(force=True)
        elif self.out.exists():
            attrs = self._check_same()
            if int(attrs.get("points_completed", -1)) == int(attrs.get("points", 0)):
                self.remove_parts()
                return open_sweep(self.out)
        marker = self.parts / PARTS_MARKER
        if resume and marker.is_file() and marker.read_text() != self._identity():
            raise SweepError(f"{self.parts} holds the points of another sweep; refusing to resume it "
                             f"(pass --overwrite to replace it)")
        self.parts.mkdir(exist_ok=True)
        marker.write_text(self._identity())
        return None

    def _identity(self) -> str:
        """The base scene's hash and the axes, as the marker file of OUT.parts holds them."""
        return json.dumps({"base_scene_sha256": scene_hash(self.scene.to_toml()),
                           "axes": [[a.key, list(a.values)] for a in self.axes]}) + "\n"

    def _check_same(self) -> dict:
        """OUT's root attributes, once they and its swept coordinates match this sweep."""
        try:
            attrs, coords = read_header(self.out)
        except OSError as err:
            raise SweepError(f"{self.out} is not a readable sweep file (corrupt or truncated?): {err}") from None
        if attrs.get("format") != FORMAT:
            raise SweepError(f"{self.out} is not a grainstress sweep file (format {attrs.get('format')!r})")
        if attrs.get("base_scene_sha256") != scene_hash(self.scene.to_toml()):
            raise SweepError(f"{self.out} holds a sweep of another scene; refusing to resume it with "
                             f"{self.scene.name!r} (pass --overwrite to replace it)")
        keys = attrs.get("sweep_keys", [])
        keys = [keys] if isinstance(keys, str) else keys
        if keys != [a.key for a in self.axes] or any(coords.get(a.key) != list(a.values) for a in self.axes):
            raise SweepError(f"{self.out} holds a sweep over other values "
                             f"({', '.join(f'{k}={coords.get(k)}' for k in keys)}); "
                             f"refusing to resume it (pass --overwrite to replace it)")
        return attrs

    def write(self, ds: xr.Dataset) -> None:
        write_dataset(ds, self.out)
        self.dirty, self.written = False, time.monotonic()

    def remove_parts(self, force: bool = False) -> None:
        """Delete OUT.parts (only a folder this module made: it holds the marker file)."""
        if not self.parts.is_dir():
            return
        if (self.parts / PARTS_MARKER).is_file():
            shutil.rmtree(self.parts)
        elif force:
            raise SweepError(f"{self.parts} exists and was not made by grainstress sweep; remove it first")
