"""Stacking a sweep: the datasets of its grid points as one Dataset over the swept dimensions.

Points of one layout (the same variables, dims, shapes, dtypes and
coordinates: the usual case) are stacked with NumPy, every value unchanged,
so a point of the stack holds the bits of its own run; points that differ
(a sweep of ``silo.height`` changes ``depth``) go through xarray's outer join,
NaN where a point has no value.  A point not run yet is NaN throughout (its
integer variables then become floats).  Provenance attributes shared by every
finished point stay root attributes; the others become ``point_NAME``
variables over the swept dims.  The layout of the result is described in
:mod:`grainstress.runners.sweep`.
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from grainstress.io.provenance import scene_hash
from grainstress.runners.sweep_grid import Axis
from grainstress.scene import Scene

FORMAT = "grainstress-sweep"
SWEEP_VERSION = 1
_PER_RUN_ATTRS = ("run_summary",)          # in memory only, never in a results file: dropped alike


def stack(datasets: list[xr.Dataset | None], axes: list[Axis], scenes: list[Scene], base: Scene) -> xr.Dataset:
    """The points' datasets (grid order; ``None``: not run yet) as one Dataset over the swept dims."""
    keys = [a.key for a in axes]
    shape = tuple(len(a.values) for a in axes)
    ds = _stack_same(datasets, axes, shape) if _same_layout(datasets) else _stack_outer(datasets, axes, shape)
    ds = ds.transpose(*keys, ...)
    for a in axes:
        ds[a.key].attrs.update({"long_name": f"swept scene key {a.key}", "scene_key": a.key})
    present = np.array([d is not None for d in datasets])
    ds["point_done"] = (keys, present.reshape(shape), {"long_name": "the point's ensemble is complete"})
    ds["scene_toml"] = (keys, np.array([s.to_toml() for s in scenes]).reshape(shape),
                        {"long_name": "resolved scene of the point (TOML)"})
    common = _provenance(ds, [d.attrs if d is not None else None for d in datasets], keys, shape)
    ds.attrs.update(common)
    base_toml = base.to_toml()
    ds.attrs.update({"format": FORMAT, "sweep_version": SWEEP_VERSION, "sweep_keys": keys,
                     "base_scene_toml": base_toml, "base_scene_sha256": scene_hash(base_toml),
                     "points": int(present.size), "points_completed": int(present.sum())})
    return ds


def _same_layout(datasets: list[xr.Dataset | None]) -> bool:
    """Whether every finished point has the same variables, dims, shapes, dtypes and coordinates."""
    have = [d for d in datasets if d is not None]
    first = have[0]
    sig = {k: (v.dims, v.shape, v.dtype) for k, v in first.variables.items()}
    return all({k: (v.dims, v.shape, v.dtype) for k, v in d.variables.items()} == sig
               and all(np.array_equal(d.variables[c].values, first.variables[c].values) for c in first.coords)
               for d in have[1:])


def _stack_same(datasets: list[xr.Dataset | None], axes: list[Axis], shape: tuple) -> xr.Dataset:
    """Stack points of one layout with NumPy: each variable's values, unchanged, at its grid point."""
    keys = [a.key for a in axes]
    first = next(d for d in datasets if d is not None)
    pending = any(d is None for d in datasets)
    data = {}
    for name, var in first.data_vars.items():
        dtype = np.result_type(var.dtype, np.float64) if pending and var.dtype.kind in "iub" else var.dtype
        blank = np.full(var.shape, np.nan if dtype.kind in "fc" else 0, dtype=dtype)
        values = np.stack([np.asarray(d.variables[name].values, dtype=dtype) if d is not None else blank
                           for d in datasets])
        data[name] = (keys + list(var.dims), values.reshape(shape + var.shape), var.attrs)
    coords = {k: (k, np.asarray(a.values)) for k, a in zip(keys, axes)}
    coords.update({c: first[c].variable for c in first.coords})
    return xr.Dataset(data, coords=coords)


def _stack_outer(datasets: list[xr.Dataset | None], axes: list[Axis], shape: tuple) -> xr.Dataset:
    """Stack points whose coordinates or variables differ: xarray's outer join, NaN where a point has none."""
    keys = [a.key for a in axes]
    template = next(d for d in datasets if d is not None)
    blank = _strip(template).where(False)           # a pending point: NaN everywhere
    tiles = np.empty(shape, dtype=object)
    for flat, idx in enumerate(np.ndindex(shape)):
        d = _strip(datasets[flat]) if datasets[flat] is not None else blank
        tiles[idx] = d.expand_dims({k: [a.values[j]] for k, a, j in zip(keys, axes, idx)})
    return xr.combine_nested(tiles.tolist(), concat_dim=keys, join="outer", data_vars="all", coords="different",
                             compat="equals", combine_attrs="drop")


def _strip(ds: xr.Dataset) -> xr.Dataset:
    ds = ds.copy(deep=False)
    ds.attrs = {}
    return ds


def _provenance(ds: xr.Dataset, attrs: list[dict | None], keys: list[str], shape: tuple) -> dict:
    """Attributes equal at every finished point (returned, for the root) and the others as
    ``point_NAME`` variables over the swept dims (added to ``ds``)."""
    have = [a for a in attrs if a is not None]
    names = sorted({k for a in have for k in a} - set(_PER_RUN_ATTRS))
    common = {}
    for name in names:
        vals = [a.get(name) if a is not None else None for a in attrs]
        seen = [v for a, v in zip(attrs, vals) if a is not None]
        if all(name in a for a in have) and all(_same(v, seen[0]) for v in seen):
            common[name] = seen[0]
            continue
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in seen)
        if numeric:
            arr = np.array([np.nan if v is None else v for v in vals], dtype=float)
        else:
            arr = np.array(["" if v is None else str(v) for v in vals])
        ds[f"point_{name}"] = (keys, arr.reshape(shape), {"long_name": f"provenance attribute {name} of the point"})
    return common


def _same(a, b) -> bool:
    return type(a) is type(b) and (np.array_equal(a, b) if isinstance(a, (list, np.ndarray)) else a == b)
