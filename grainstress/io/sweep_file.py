"""The sweep file: an ``xarray.Dataset`` written with h5py in the netCDF-4 layout.

Every dimension is an HDF5 dimension scale holding its coordinate (as in the
results files, :mod:`grainstress.io.hdf5`), so ``xarray.open_dataset(path,
engine="h5netcdf")`` reads it.  Written directly with h5py rather than by
``Dataset.to_netcdf``: h5netcdf's writer looks every dimension up again for
each variable, a cost per variable that dominates a sweep of many small
variables.  Only what results hold is supported: numbers, booleans
(stored as int8 with the attribute ``dtype = "bool"``, which xarray decodes)
and strings (variable-length UTF-8), with string, number or list-of-string
attributes.  The file is built in memory and written to ``PATH.partial``, then renamed over
``PATH`` (atomic on POSIX), as the results files are (:func:`grainstress.io.hdf5.commit_image`): a
killed writer leaves the previous file, and a full disk or a file-size limit is a
``ResultsFileError`` naming the path (HDF5's own disk driver crashed the process there).
"""
from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import xarray as xr

from grainstress.io.hdf5 import commit_image

COMPRESS_FROM = 4096          # elements: larger numeric variables are gzip-compressed
_PHONY = "This is a netCDF dimension but not a netCDF variable."


def write_dataset(ds: xr.Dataset, path: str | Path) -> None:
    """Write ``ds`` to ``path`` atomically (built in memory, then through ``PATH.partial``)."""
    commit_image(path, lambda f: _fill(f, ds))


def read_header(path: str | Path) -> tuple[dict, dict]:
    """``(root attributes, {dimension: coordinate values as a list})`` of a file, read with h5py
    without building a Dataset (what resuming checks; reading the whole file through xarray
    costs far more)."""
    with h5py.File(path, "r") as f:
        attrs = {k: _plain(v) for k, v in f.attrs.items()}
        coords = {name: _plain(d[()]) for name, d in f.items()
                  if isinstance(d, h5py.Dataset) and d.attrs.get("CLASS") == b"DIMENSION_SCALE"}
    return attrs, coords


def _plain(v):
    """An HDF5 value as plain Python: str for bytes, lists for arrays, numbers for NumPy scalars."""
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()] if v.ndim else _plain(v.item())
    if isinstance(v, np.generic):
        return v.item()
    return v


def _fill(f: h5py.File, ds: xr.Dataset) -> None:
    scales = {}
    for dim, size in ds.sizes.items():
        if dim in ds.variables:
            d = scales[dim] = _create(f, dim, ds.variables[dim].values)
            _attrs(d, ds.variables[dim].attrs)
            d.make_scale(dim)
        else:
            d = scales[dim] = f.create_dataset(dim, shape=(size,), dtype="f4")
            d.make_scale(f"{_PHONY}{size:10d}")
    for name, var in ds.variables.items():
        if name in ds.sizes:
            continue
        d = _create(f, name, var.values)
        for i, dim in enumerate(var.dims):
            d.dims[i].attach_scale(scales[dim])
        _attrs(d, var.attrs)
        if var.dtype == bool:
            d.attrs["dtype"] = "bool"
    _attrs(f, ds.attrs)


def _create(f: h5py.File, name: str, values: np.ndarray) -> h5py.Dataset:
    values = np.asarray(values)
    if values.dtype.kind in "OUS":
        return f.create_dataset(name, data=values.astype(object), dtype=h5py.string_dtype())
    if values.dtype == bool:
        values = values.astype(np.int8)
    compression = "gzip" if values.size >= COMPRESS_FROM and values.ndim else None
    return f.create_dataset(name, data=values, compression=compression)


def _attrs(obj, attrs: dict) -> None:
    for k, v in attrs.items():
        if isinstance(v, bool):
            v = int(v)
        if isinstance(v, (list, tuple)) and all(isinstance(x, str) for x in v):
            v = np.array(v, dtype=h5py.string_dtype())
        obj.attrs[k] = v
