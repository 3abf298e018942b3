"""Compressed HDF5 datasets written chunk by chunk in parallel threads, and copied without recompressing.

HDF5 runs its filters (byte shuffle, then deflate) on one chunk at a time in the calling thread, so a
large compressed dataset (the full fields of ``observe.fields``: 64 realisations × 2 channels ×
1024 × 1024 float64 is 1.07 GB) is written at one core's deflate rate.  Here the same two filters run
in a thread pool (``zlib`` releases the GIL) and each chunk goes in through HDF5's direct chunk write,
with the filter pipeline declared on the dataset, so the file is an ordinary shuffle + gzip dataset that
any HDF5 reader (h5py, h5netcdf, netCDF-C) decodes.  :class:`Stored` keeps the compressed chunks of a
write-once dataset so that a later full write of the same data puts the same bytes in again instead of
compressing it a second time.

The filters: HDF5's shuffle (H5Z_FILTER_SHUFFLE) stores byte k of every element together, for k = 0 ..
itemsize - 1; deflate (H5Z_FILTER_DEFLATE) is zlib's ``compress2`` of the result, zlib format.  Edge
chunks are full chunks in HDF5, padded here with zeros beyond the dataset's extent.
"""
from __future__ import annotations

import itertools
import os
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

LEVEL = 1                          # deflate level: with the shuffle, smaller and faster than gzip's default 4
PARALLEL_BYTES = 8 << 20           # smaller datasets go through HDF5's own filters
CHUNK_BYTES = 1 << 20              # a thread's unit of work: large beside the per-chunk Python cost
MIN_THREADS = 2                    # one CPU: HDF5's own filters (the same deflate rate as zlib's, ~80 MB/s on a field)


def compression(size: int) -> dict:
    """The filters of a compressed dataset of ``size`` elements (none below 4097 elements)."""
    return {"compression": "gzip", "compression_opts": LEVEL, "shuffle": True} if size > 4096 else {}


@dataclass(frozen=True)
class Stored:
    """A compressed dataset's chunks as written: (chunk shape, [(offset, bytes)]), for a later copy."""
    shape: tuple
    dtype: str
    chunks: tuple
    pieces: tuple


def chunk_shape(shape: tuple, itemsize: int, target: int | None = None) -> tuple:
    """Chunks of about ``target`` bytes (default ``CHUNK_BYTES``), whole along the trailing axes (a field's
    rows stay together)."""
    target = target or CHUNK_BYTES
    out, size = [1] * len(shape), itemsize
    for i in range(len(shape) - 1, -1, -1):
        if size * shape[i] <= target:
            out[i] = shape[i]
            size *= shape[i]
        else:
            out[i] = max(1, target // size)
            break
    return tuple(out)


def _encode(block: np.ndarray) -> bytes:
    """Shuffle then deflate one full chunk (C order), as HDF5's filters would."""
    b = np.ascontiguousarray(block)
    shuffled = b.reshape(-1).view(np.uint8).reshape(-1, b.dtype.itemsize).T.tobytes()
    return zlib.compress(shuffled, LEVEL)


def _blocks(values: np.ndarray, chunks: tuple):
    """(offset, full chunk) of every chunk of ``values``, edge chunks padded with zeros."""
    ranges = [range(0, n, c) for n, c in zip(values.shape, chunks)]
    for offset in itertools.product(*ranges):
        part = values[tuple(slice(o, o + c) for o, c in zip(offset, chunks))]
        if part.shape != chunks:
            full = np.zeros(chunks, dtype=values.dtype)
            full[tuple(slice(0, n) for n in part.shape)] = part
            part = full
        yield offset, part


def write(group, name: str, values: np.ndarray, stored: Stored | None = None, threads: int | None = None):
    """Create dataset ``name`` of ``group`` holding ``values`` with :func:`compression`'s filters.

    Large datasets are compressed in ``threads`` threads (default: the CPUs; below ``MIN_THREADS``, by
    HDF5's own filters, their chunks then read back for the :class:`Stored`) and written chunk by chunk;
    with ``stored`` (the same values written before, :class:`Stored` of this shape and dtype) its chunks
    are written again as they are.  Returns (the dataset, the :class:`Stored` of what was written, or None
    where HDF5's own filters wrote it)."""
    values = np.asarray(values)
    opts = compression(values.size)
    if not opts or values.nbytes < PARALLEL_BYTES:
        return group.create_dataset(name, data=values, **opts), None
    chunks = chunk_shape(values.shape, values.dtype.itemsize)
    if stored is None or (stored.shape, stored.dtype, stored.chunks) != (values.shape, values.dtype.str, chunks):
        threads = threads or os.cpu_count() or 1
        if threads < MIN_THREADS:
            # one thread: HDF5's own filters (the same zlib), then its chunks read back for a later copy
            d = group.create_dataset(name, data=values, chunks=chunks, **opts)
            offsets = [d.id.get_chunk_info(i).chunk_offset for i in range(d.id.get_num_chunks())]
            return d, Stored(values.shape, values.dtype.str, chunks,
                             tuple((o, d.id.read_direct_chunk(o)[1]) for o in offsets))
        blocks = list(_blocks(values, chunks))
        with ThreadPoolExecutor(max_workers=threads) as pool:
            data = list(pool.map(lambda ob: _encode(ob[1]), blocks))
        stored = Stored(values.shape, values.dtype.str, chunks,
                        tuple((offset, piece) for (offset, _), piece in zip(blocks, data)))
    d = group.create_dataset(name, shape=values.shape, dtype=values.dtype, chunks=chunks, **opts)
    for offset, piece in stored.pieces:
        d.id.write_direct_chunk(offset, piece, 0)
    return d, stored


__all__ = ["CHUNK_BYTES", "LEVEL", "PARALLEL_BYTES", "Stored", "chunk_shape", "compression", "write"]
