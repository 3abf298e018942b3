"""One HDF5 file per run, readable by ``xarray.open_dataset(path, engine="h5netcdf")``.

Every dimension is an HDF5 dimension scale holding its coordinate values;
every variable of :func:`grainstress.results.to_dataset` is a dataset with
those scales attached.  The resolved scene is the string dataset
``scene_toml``; provenance is in the root attributes.  No pickled objects:
only numbers and strings.

Each write goes to ``PATH.partial`` and is then renamed over ``PATH``
(atomic on POSIX), so a run killed at any moment leaves either the previous
complete file or the new one, never a torn one.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from ..observables.layout import LAYOUT_VERSION, MOMENT_DIMS
from ..observables.moments import Moments

FORMAT = "grainstress-results"


class ResultsFileError(RuntimeError):
    """A results file is missing, corrupt, truncated or does not match the scene."""


def write(res, path: str | Path) -> None:
    path = Path(path)
    ds = res.dataset
    tmp = path.with_name(path.name + ".partial")
    try:
        with h5py.File(tmp, "w") as f:
            for name, coord in ds.coords.items():
                d = f.create_dataset(name, data=np.asarray(coord.values))
                d.make_scale(name)
            for name, var in ds.data_vars.items():
                d = f.create_dataset(name, data=np.asarray(var.values), compression=_compress(var))
                for i, dim in enumerate(var.dims):
                    d.dims[i].attach_scale(f[dim])
                for k, v in var.attrs.items():
                    d.attrs[k] = v
            f.create_dataset("scene_toml", data=res.scene.to_toml(), dtype=h5py.string_dtype())
            if res.tree is not None:
                _write_tree(f.create_group("merge_tree"), res.tree)
            for k, v in ds.attrs.items():
                f.attrs[k] = json.dumps(v) if isinstance(v, (list, dict)) else v
            f.attrs["format"] = FORMAT
            f.attrs["layout_version"] = LAYOUT_VERSION
            f.flush()
        os.replace(tmp, path)
    except OSError as err:
        _cleanup(tmp)
        raise ResultsFileError(f"cannot write results to {path}: {err.strerror or err}") from None


def _write_tree(g, tree) -> None:
    """The merge tree's completed blocks: exactly the state ``--resume`` continues from."""
    g.attrs["granules"] = tree.count
    for i, (level, node) in enumerate(tree.nodes):
        ng = g.create_group(f"node_{i:03d}")
        ng.attrs["level"] = level
        for key, v in node.items():
            if isinstance(v, Moments):
                ng[f"{key}/n"] = np.broadcast_to(v.n, v.mean.shape)
                ng[f"{key}/mean"] = v.mean
                ng[f"{key}/m2"] = v.m2
            else:
                ng[f"{key}/counts"] = v


def _read_tree(g) -> list:
    nodes = []
    for name in sorted(g):
        ng = g[name]
        node = {}
        for key in ng:
            d = ng[key]
            node[key] = (Moments(d["n"][()].astype(np.int64), d["mean"][()], d["m2"][()]) if "mean" in d
                         else d["counts"][()].astype(np.int64))
        nodes.append((int(ng.attrs["level"]), node))
    return nodes


def _compress(var):
    return "gzip" if var.size > 4096 else None


def _cleanup(tmp: Path) -> None:
    try:
        tmp.unlink()
    except OSError:
        pass


def read_raw(path: str | Path) -> dict:
    """The scene text, provenance, merged state, samples and fields stored in ``path``."""
    path = Path(path)
    if not path.is_file():
        raise ResultsFileError(f"no results file at {path}")
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise ResultsFileError(f"{path} is not a readable HDF5 file (corrupt or truncated?): {err}") from None
    with f:
        if f.attrs.get("format") != FORMAT:
            raise ResultsFileError(f"{path} is not a grainstress results file")
        version = int(f.attrs.get("layout_version", -1))
        if version != LAYOUT_VERSION:
            raise ResultsFileError(f"{path} has output layout version {version}; this grainstress "
                                   f"reads layout {LAYOUT_VERSION} (written by another code version)")
        try:
            attrs = {k: _attr(v) for k, v in f.attrs.items()}
            scene_toml = f["scene_toml"][()].decode()
            state = {}
            for key in MOMENT_DIMS:
                if f"{key}_mean" in f:
                    state[key] = Moments(f[f"{key}_n"][()].astype(np.int64), f[f"{key}_mean"][()],
                                         f[f"{key}_m2"][()])
            if "hist_counts" in f:
                state["hist_counts"] = np.concatenate(
                    [f["hist_under"][()][:, None], f["hist_counts"][()], f["hist_over"][()][:, None]], axis=1
                ).astype(np.int64)
            samples = {}
            if "response_samples" in f:
                for i, s in enumerate(f["response_samples"][()]):
                    samples[int(f["sample"][i])] = s
            fields = {}
            if "field_w" in f:
                idx = f["field_realisation"][()]
                w = f["field_w"][()]
                g = f["field_g"][()] if "field_g" in f else None
                for j, r in enumerate(idx):
                    fields[int(r)] = np.stack([w[j]] + ([g[j]] if g is not None else []))
            tree_nodes = _read_tree(f["merge_tree"]) if "merge_tree" in f else []
        except (KeyError, OSError, ValueError) as err:
            raise ResultsFileError(f"{path} is incomplete or corrupt: {err}") from None
    return {"attrs": attrs, "scene_toml": scene_toml, "state": state, "samples": samples, "fields": fields,
            "tree_nodes": tree_nodes}


def _attr(v):
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, str) and v[:1] in "[{":
        try:
            return json.loads(v)
        except ValueError:
            return v
    if isinstance(v, np.generic):
        return v.item()
    return v
