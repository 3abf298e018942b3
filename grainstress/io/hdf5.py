"""One HDF5 file per run, readable by ``xarray.open_dataset(path, engine="h5netcdf")``.

Every dimension is an HDF5 dimension scale holding its coordinate values;
every variable of :func:`grainstress.results.to_dataset` is a dataset with
those scales attached.  The resolved scene is the string dataset
``scene_toml``; provenance is in the root attributes; the merge tree that
``--resume`` continues from is the group ``merge_tree``.  No pickled
objects: only numbers and strings.

Crash safety.  Every write goes to ``PATH.partial``, which is then renamed
over ``PATH`` (atomic on POSIX), so a run killed at any moment leaves either
the previous complete file or the new one, never a torn one; a reader that
holds ``PATH`` open keeps the old file and neither blocks the writer nor sees
a half-written update.  (No fsync: this protects against a killed process,
not against losing power.)  Every dataset and the covered attributes carry
checksums (:mod:`grainstress.io.integrity`), written in that same rename.

Full disk, size limit.  HDF5 never writes to the disk itself: the file is
built in memory (HDF5's core driver, :meth:`h5py.File.in_memory`) and its
image written to ``PATH.partial`` by plain Python I/O, after checking that the
free space and the file-size limit (``ulimit -f``) leave room for it.  When
HDF5's own sec2 driver met ENOSPC or EFBIG, its metadata cache kept dirty
entries it could not flush; closing each dataset retried the flush and failed
("Can't decrement id ref count", ignored in h5py's ``__dealloc__``), and
``H5Fclose`` then ran on half-closed objects and crashed the process
(SIGSEGV, exit 139, leaving ``PATH.partial``).  Built in memory, HDF5 cannot
meet a write error; a failed write of the image is an ordinary ``OSError``:
the partial file is removed, the previous ``PATH`` is untouched and the error
becomes a :class:`ResultsFileError`.  The cost is the file's size in memory
while it is written, twice for an update (the previous image and the new one).

Cost per batch.  :class:`ResultsWriter` keeps the atomic rename but writes
the constant parts (coordinates and dimension scales, variable attributes,
scene, provenance, samples and fields) only in a *full* write: the first one
of a run, the final one, and any whose layout differs from the previous one
(a sample or field arrives, the merge tree needs more rows than the file
has).  Every other batch reads the previous file's image into memory, overwrites in
place the datasets that change (the moments,
counts and derived variables, and the merge-tree rows from the first node
that changed), updates the numeric attributes and renames: the full
rewrite's cost is HDF5 object creation, which an update avoids.  The writer
takes :func:`grainstress.results.variables` (:class:`_Plain`), not an xarray
Dataset.  Updating ``PATH`` itself in place (no copy, no rename) would leave a
torn file whenever the writer is killed mid-update and fail whenever a reader
holds the file (xarray keeps files open; HDF5 locks them), for a small saving.
The measured costs: benchmarks/RESULTS.md.

Datasets updated in place are contiguous (no compression): rewriting a
compressed chunk in place reallocates it, and the freed space would stay in
the file, growing it with every batch.  The final write compresses large
arrays again, as do full writes for write-once data (shuffle + deflate level 1,
in threads for large arrays: :mod:`grainstress.io.chunks`); a write-once array
that an earlier full write of the same writer compressed goes in again as its
stored chunks, with its digest, without being compressed or hashed again (the
writer holds those chunks in memory for the run: the fields' compressed size).

The merge tree is stored stacked: ``merge_tree/levels`` (rows,) and, for each
observable, ``merge_tree/KEY/{n,mean,m2}`` or ``merge_tree/KEY/counts`` of
shape (rows, *state shape); the first ``nodes`` rows (a group attribute) are
the tree, oldest block first, and later rows are zero.  Files of the
earlier one-group-per-node tree (``merge_tree/node_000``, ...) are still read.
"""
from __future__ import annotations

import json
import logging
import os
import resource
import shutil
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from grainstress.io import chunks, integrity
from grainstress.observables.layout import LAYOUT_VERSION, MOMENT_DIMS, READ_LAYOUTS
from grainstress.observables.moments import GRANULE, Moments

FORMAT = "grainstress-results"
TREE_ENCODING = "stacked"          # merge_tree.attrs["encoding"]; absent: one group per node (legacy)
# variables that hold single realisations: they change only when a sample or field arrives, and
# the sample/field indices are part of the layout, so an in-place update leaves them alone
WRITE_ONCE = ("response_samples", "field_w", "field_g")
# A full write gives the merge tree room for as many nodes as the run can have (the bit length of
# its granule count) when those rows cost at most this many bytes, so that its node count, which
# rises and falls like a binary counter, never forces another full write; a larger tree gets
# exactly the rows it needs and grows (by a full write) when a batch needs more, at most
# log2(granules) times in a run.
TREE_ROOM_BYTES = 4 << 20

log = logging.getLogger("grainstress")


class ResultsFileError(RuntimeError):
    """A results file is missing, corrupt, truncated or does not match the scene."""


def write(res, path: str | Path) -> None:
    """Write ``res`` to ``path`` as one complete file (atomically, through ``PATH.partial``)."""
    path = Path(path)
    ds = _Plain(res)
    _commit(path, lambda: _image(lambda f: _write_all(f, res, ds, compress_all=True, digests=_RowDigests())))


def _commit(path: Path, build) -> None:
    """``build()`` the file's image, write it to ``PATH.partial`` and rename that over ``path`` (atomic on
    POSIX); on any error the partial file is removed, and an OSError (full disk, size limit, unwritable
    folder) becomes a ResultsFileError."""
    tmp = _partial(path)
    try:
        image = build()
        _check_room(path, len(image))
        _write_bytes(tmp, image)
        os.replace(tmp, path)
    except BaseException as err:
        _cleanup(tmp)
        if isinstance(err, OSError):
            raise ResultsFileError(f"cannot write results to {path}: {err.strerror or err}") from None
        raise


def commit_image(path: str | Path, fill) -> None:
    """Write the HDF5 file that ``fill(f)`` builds to ``path``: built in memory, then written and renamed as
    :func:`_commit` does (a full disk or a size limit is a ResultsFileError, never a crash in HDF5's driver).
    Used by the sweep file (:mod:`grainstress.io.sweep_file`)."""
    _commit(Path(path), lambda: _image(fill))


def _write_bytes(tmp: Path, image: bytes) -> None:
    """Write the image to ``tmp`` (plain buffered I/O: ENOSPC or EFBIG is an OSError, nothing worse)."""
    with open(tmp, "wb") as fh:
        fh.write(image)


def _image(fill, base: bytes | None = None) -> bytes:
    """The bytes of an HDF5 file built in memory by ``fill(f)``, starting from the image ``base`` (an
    existing file, opened read-write) or from an empty file."""
    f = h5py.File.in_memory(file_image=base) if base is not None else h5py.File.in_memory()
    try:
        fill(f)
        f.flush()
        return f.id.get_file_image()
    finally:
        f.close()


def _check_room(path: Path, size: int) -> None:
    """Refuse, before writing, an image that the free space or the file-size limit cannot hold."""
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if soft != resource.RLIM_INFINITY and size > soft:
        raise ResultsFileError(f"cannot write results to {path}: the file needs {size} bytes, beyond the "
                               f"file-size limit of {soft} bytes (ulimit -f)")
    try:
        free = shutil.disk_usage(path.resolve().parent).free
    except OSError:
        return                       # the write itself will say what is wrong
    if size > free:
        raise ResultsFileError(f"cannot write results to {path}: the file needs {size} bytes and its file "
                               f"system has {free} free (No space left on device)")


@dataclass
class _Committed:
    """What the file at ``path`` holds, as this writer last wrote it."""

    layout: tuple           # see _layout: an in-place update needs the same layout
    rows: int               # merge-tree rows in the file
    nodes: list             # the (level, summary) tuples written, held so that identity compares safely
    numbers: dict           # numeric root attributes written
    stat: tuple             # (device, inode, size, mtime) of the file after the rename


class ResultsWriter:
    """The results file of one run, updated after every batch (see the module docstring).

    ``write(res)`` returns ``"full"`` or ``"update"``; ``full_writes`` and
    ``updates`` count them.  Any doubt about the file on disk (it was
    replaced or touched since this writer's last write, or its layout
    differs) gives a full write, never an update of someone else's file.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._last: _Committed | None = None
        self._scene = self._toml = None
        self._digests = _RowDigests()
        self._once: dict = {}                    # write-once arrays' compressed chunks (_write_all)
        self.full_writes = 0
        self.updates = 0

    def write(self, res) -> str:
        ds = _Plain(res)
        if res.scene is not self._scene:               # the TOML text enters the layout every batch
            self._scene, self._toml = res.scene, res.scene.to_toml()
        layout = _layout(res, ds, self._toml)
        nodes = list(res.tree.nodes) if res.tree is not None else []
        final = res.completed >= res.scene.ensemble.realisations
        last, self._last = self._last, None      # forgotten until this write has committed
        kind = "full"
        rows = _tree_capacity(res, nodes, final)

        def build():
            nonlocal kind, rows
            if not final and last is not None and last.layout == layout and len(nodes) <= last.rows \
                    and last.stat is not None and _stat(self.path) == last.stat:
                base = self.path.read_bytes()
                try:
                    image = _image(lambda f: _update(f, res, ds, nodes, last, self._digests), base)
                    kind, rows = "update", last.rows
                    return image
                except (KeyError, ValueError, TypeError) as err:
                    # the file is not laid out as this writer left it: write it whole instead
                    log.debug("in-place update of %s failed (%s); writing it whole", self.path, err)
            return _image(lambda f: _write_all(f, res, ds, compress_all=final, rows=rows, digests=self._digests,
                                               once=self._once))

        _commit(self.path, build)
        self._last = _Committed(layout, rows, nodes, _numbers(ds.attrs), _stat(self.path))
        if kind == "full":
            self.full_writes += 1
        else:
            self.updates += 1
        return kind


class _RowDigests:
    """Digests of the stacked merge-tree datasets (:func:`grainstress.io.integrity.tree_digest`) from
    per-row digests cached by node: a node's rows never change while it is in the tree, so each row
    is hashed once however many batches the file is rewritten."""

    def __init__(self):
        self._by_node: dict[int, tuple] = {}     # id(node) -> (node, {dataset: row digest})

    def digests(self, nodes: list) -> dict[str, str]:
        fields = _tree_fields(nodes)
        cache, per = {}, {f"{key}/{field}": [] for key, field, _, _ in fields}
        for i, node in enumerate(nodes):
            hit = self._by_node.get(id(node))
            if hit is None or hit[0] is not node:
                hit = (node, {f"{key}/{field}": integrity.row_digest(
                    _tree_rows(nodes, key, field, shape, dtype, i, i + 1)[0]) for key, field, shape, dtype in fields})
            cache[id(node)] = hit
            for name in per:
                per[name].append(hit[1][name])
        self._by_node = cache
        out = {f"merge_tree/{key}/{field}": integrity.tree_digest(np.dtype(dtype).str, tuple(shape), per[f"{key}/{field}"])
               for key, field, shape, dtype in fields}
        levels = _levels(nodes, 0, len(nodes))
        out["merge_tree/levels"] = integrity.tree_digest(levels.dtype.str, (), [integrity.row_digest(v) for v in levels])
        return out


class _V:
    """One variable as the writer needs it: dims, a NumPy array, attributes."""

    def __init__(self, dims, values, attrs):
        self.dims, self.values, self.attrs = tuple(dims), np.asarray(values), attrs
        self.shape, self.dtype, self.size = self.values.shape, self.values.dtype, self.values.size


class _Plain:
    """The variables of a :class:`~grainstress.results.Results`, straight from
    :func:`grainstress.results.variables` (no xarray Dataset: measured on 2 cores, the first batch's
    write 436 -> 51 ms, since the first Dataset of a process imports dask.array, and an update
    3.2 -> 1.9 ms on the benchmark scene)."""

    def __init__(self, res):
        from grainstress.results import variables

        data, coords, attrs = variables(res)
        self.data = [(k, _V(*v)) for k, v in data.items()]
        self.coords = [(k, _V(*v)) for k, v in coords.items()]     # dimension coordinates first, then positions
        self.attrs = attrs


def _partial(path: Path) -> Path:
    return path.with_name(path.name + ".partial")


def _stat(path: Path) -> tuple | None:
    """Which file is at ``path`` and whether it changed: (device, inode, size, mtime); None if none is."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _numbers(attrs) -> dict:
    return {k: v for k, v in attrs.items() if _is_number(v)}


def _attr_value(v):
    return json.dumps(v) if isinstance(v, (list, dict)) else v


def _layout(res, ds, scene_toml: str) -> tuple:
    """Everything about the file that an in-place update leaves as it is.

    Coordinates are functions of the scene and the field indices, both in
    here; numeric root attributes enter by type only (they are updated).
    """
    variables = tuple((name, v.dims, v.shape, v.dtype.str, tuple((k, repr(a)) for k, a in v.attrs.items()))
                      for name, v in ds.data)
    coords = tuple((name, c.shape, c.dtype.str) for name, c in ds.coords)
    attrs = tuple((k, np.asarray(v).dtype.str if _is_number(v) else repr(_attr_value(v))) for k, v in ds.attrs.items())
    return (variables, coords, attrs, scene_toml, tuple(sorted(res.samples)), tuple(sorted(res.fields)),
            None if res.tree is None else _tree_fields(res.tree.nodes))


# -- writing ---------------------------------------------------------------------------------

def _tree_capacity(res, nodes: list, final: bool) -> int:
    """Merge-tree rows of a full write: the nodes, plus room to spare while the run goes on."""
    if final or not nodes:
        return len(nodes)
    most = (-(-res.scene.ensemble.realisations // GRANULE)).bit_length()
    row_bytes = sum(int(np.prod(shape)) * np.dtype(dtype).itemsize for _, _, shape, dtype in _tree_fields(nodes))
    return max(len(nodes), most) if most * row_bytes <= TREE_ROOM_BYTES else len(nodes)


def _write_all(f, res, ds, compress_all: bool, rows: int | None = None, digests: "_RowDigests | None" = None,
               once: dict | None = None) -> None:
    """Every dataset of the file; ``once`` (a writer's memo: name -> (indices key, chunks.Stored, digest)) lets a
    full write put the write-once arrays of an earlier full write in again without compressing or hashing them."""
    aux = []                                     # CF auxiliary coordinates: positions beside the indices
    for name, coord in ds.coords:
        values = np.asarray(coord.values)
        d = f.create_dataset(name, data=values)
        if coord.dims == (name,):
            d.make_scale(name)
        else:
            for i, dim in enumerate(coord.dims):
                d.dims[i].attach_scale(f[dim])
            aux.append((name, set(coord.dims)))
        for k, v in coord.attrs.items():
            d.attrs[k] = v
        _put_digest(d.id, integrity.array_digest(values), create=True)
    for name, var in ds.data:
        # in-place updates need contiguous data (see the module docstring); write-once data and
        # a file that will not be updated again (the final one) are compressed, large arrays in threads
        # (:mod:`.chunks`); a write-once array already written by this writer goes in as its stored chunks
        values = np.asarray(var.values)
        digest = None
        if name in WRITE_ONCE and once is not None:
            key = (values.shape, values.dtype.str, tuple(sorted(res.samples if name == "response_samples"
                                                             else res.fields)))
            hit = once.get(name)
            if hit and hit[0] == key:              # its stored chunks and digest, as written before
                d, stored = chunks.write(f, name, values, hit[1])
                digest = hit[2]
            else:
                # hashed on a thread while chunks.write compresses it (hashlib and zlib release the GIL):
                # a field of 1 GB costs one of the two, not their sum
                with ThreadPoolExecutor(max_workers=1) as pool:
                    pending = pool.submit(integrity.array_digest, values)
                    d, stored = chunks.write(f, name, values)
                    digest = pending.result()
                if stored is not None:
                    once[name] = (key, stored, digest)
        elif compress_all or name in WRITE_ONCE:
            d, _ = chunks.write(f, name, values)
        else:
            d = f.create_dataset(name, data=values)
        for i, dim in enumerate(var.dims):
            d.dims[i].attach_scale(f[dim])
        for k, v in var.attrs.items():
            d.attrs[k] = v
        on = [a for a, dims in aux if dims <= set(var.dims)]
        if on:
            d.attrs["coordinates"] = " ".join(on)    # CF: read back as coordinates of this variable
        _put_digest(d.id, digest or integrity.array_digest(values), create=True)
    toml = res.scene.to_toml()
    d = f.create_dataset("scene_toml", data=toml, dtype=h5py.string_dtype())
    _put_digest(d.id, integrity.text_digest(toml), create=True)
    tree_attrs = None
    if res.tree is not None:
        g = f.create_group("merge_tree")
        _write_tree(g, res.tree, rows)
        _set_tree_digests(f, list(res.tree.nodes), digests or _RowDigests(), create=True)
        tree_attrs = _tree_attrs(res.tree)
    for k, v in ds.attrs.items():
        f.attrs[k] = _attr_value(v)
    f.attrs["format"] = FORMAT
    f.attrs["layout_version"] = LAYOUT_VERSION
    f.attrs[integrity.ROOT_ATTR] = integrity.encode(_root_digest(ds.attrs, tree_attrs))


def _root_digest(attrs: dict, tree_attrs: dict | None) -> str:
    return integrity.attrs_digest({**attrs, "format": FORMAT, "layout_version": LAYOUT_VERSION}, tree_attrs)


def _tree_attrs(tree) -> dict:
    return {"encoding": TREE_ENCODING, "granules": tree.count, "nodes": len(tree.nodes)}


def _set_tree_digests(f, nodes: list, digests: "_RowDigests", create: bool) -> None:
    fid = f.id
    for name, hexdigest in digests.digests(nodes).items():
        _put_digest(h5py.h5o.open(fid, name.encode()), hexdigest, create)


_DIGEST = np.dtype("S64")


def _put_digest(oid, hexdigest: str, create: bool) -> None:
    """Write the checksum attribute of the object ``oid`` (a low-level id): created, or rewritten in place
    (a fixed-length string: the file does not grow).  h5py's ``attrs`` costs ~1 ms a call; this ~0.05."""
    value = np.array(integrity.encode(hexdigest), dtype=_DIGEST)
    name = integrity.ATTR.encode()
    if create:
        attr = h5py.h5a.create(oid, name, h5py.h5t.py_create(_DIGEST), h5py.h5s.create(h5py.h5s.SCALAR))
    else:
        attr = h5py.h5a.open(oid, name)
    attr.write(value)


def _update(f, res, ds, nodes: list, last: _Committed, digests: "_RowDigests | None" = None) -> None:
    """Overwrite, in a copy of the last file, what changes from batch to batch."""
    fid = f.id
    for name, var in ds.data:
        if name not in WRITE_ONCE:
            values = np.asarray(var.values)
            _overwrite(fid, name, values)
            _put_digest(h5py.h5o.open(fid, name.encode()), integrity.array_digest(values), create=False)
    tree_attrs = None
    if res.tree is not None:
        _update_tree(f, fid, res.tree, nodes, last)
        _set_tree_digests(f, nodes, digests or _RowDigests(), create=False)
        tree_attrs = _tree_attrs(res.tree)
    for k, v in _numbers(ds.attrs).items():
        if k not in last.numbers or v != last.numbers[k] or v != v:
            f.attrs.modify(k, v)      # same type and shape (the layout says so): rewritten in place
    f.attrs.modify(integrity.ROOT_ATTR, integrity.encode(_root_digest(ds.attrs, tree_attrs)))


def _overwrite(fid, name: str, values: np.ndarray, start: int | None = None) -> None:
    """Write ``values`` over dataset ``name`` (all of it, or its rows from ``start`` on)."""
    if values.size == 0:
        return
    values = np.ascontiguousarray(values)
    d = h5py.h5d.open(fid, name.encode())
    if start is None:
        d.write(h5py.h5s.ALL, h5py.h5s.ALL, values)
        return
    space = d.get_space()
    space.select_hyperslab((start,) + (0,) * (values.ndim - 1), values.shape)
    d.write(h5py.h5s.create_simple(values.shape), space, values)


def _tree_fields(nodes: list) -> tuple:
    """(key, field, row shape, dtype) of every stacked merge-tree dataset; () without nodes."""
    if not nodes:
        return ()
    out = []
    for key, v in nodes[0][1].items():
        if isinstance(v, Moments):
            out += [(key, "n", v.mean.shape, np.dtype(np.int64).str), (key, "mean", v.mean.shape, v.mean.dtype.str),
                    (key, "m2", v.m2.shape, v.m2.dtype.str)]
        else:
            out.append((key, "counts", np.shape(v), np.asarray(v).dtype.str))
    return tuple(out)


def _tree_rows(nodes: list, key: str, field: str, shape: tuple, dtype: str, lo: int, hi: int) -> np.ndarray:
    """Rows [lo, hi) of one stacked merge-tree dataset; rows past the last node are zero."""
    rows = np.zeros((hi - lo,) + tuple(shape), dtype=np.dtype(dtype))
    for i in range(lo, min(hi, len(nodes))):
        v = nodes[i][1][key]
        rows[i - lo] = (np.broadcast_to(v.n, v.mean.shape) if field == "n" else getattr(v, field)) \
            if isinstance(v, Moments) else v
    return rows


def _levels(nodes: list, lo: int, hi: int) -> np.ndarray:
    levels = np.full(hi - lo, -1, np.int64)
    for i in range(lo, min(hi, len(nodes))):
        levels[i - lo] = nodes[i][0]
    return levels


def _write_tree(g, tree, rows: int | None = None) -> None:
    """The merge tree's completed blocks, stacked: exactly the state ``--resume`` continues from.

    ``rows`` (default: the number of nodes) is the datasets' leading length; rows past the nodes are zero.
    """
    nodes = list(tree.nodes)
    rows = len(nodes) if rows is None else rows
    g.attrs["encoding"] = TREE_ENCODING
    g.attrs["granules"] = tree.count
    g.attrs["nodes"] = len(nodes)
    g.create_dataset("levels", data=_levels(nodes, 0, rows))
    for key, field, shape, dtype in _tree_fields(nodes):
        g.create_dataset(f"{key}/{field}", data=_tree_rows(nodes, key, field, shape, dtype, 0, rows))


def _update_tree(f, fid, tree, nodes: list, last: _Committed) -> None:
    # MergeTree keeps the tuple of a block it has not merged, so the rows before the first tuple
    # that is not the one written last time are unchanged; from there on everything is rewritten,
    # and rows that held nodes merged away since are zeroed
    old = last.nodes
    k = 0
    while k < min(len(old), len(nodes)) and old[k] is nodes[k]:
        k += 1
    hi = max(len(old), len(nodes))
    if hi > k:
        _overwrite(fid, "merge_tree/levels", _levels(nodes, k, hi), start=k)
        for key, field, shape, dtype in _tree_fields(nodes):
            _overwrite(fid, f"merge_tree/{key}/{field}", _tree_rows(nodes, key, field, shape, dtype, k, hi), start=k)
    g = f["merge_tree"]
    g.attrs.modify("granules", tree.count)
    g.attrs.modify("nodes", len(nodes))


def _cleanup(tmp: Path) -> None:
    try:
        tmp.unlink()
    except OSError:
        pass


# -- reading ---------------------------------------------------------------------------------

def _read_tree(g) -> list:
    if g.attrs.get("encoding") != TREE_ENCODING:
        return _read_tree_per_node(g)
    n = int(g.attrs["nodes"])
    levels = g["levels"][()]
    if not 0 <= n <= levels.shape[0] or (levels[:n] < 0).any() or (np.diff(levels[:n]) >= 0).any():
        raise ValueError(f"merge tree levels {levels[:n].tolist()} ({n} nodes) are not a binary counter")
    nodes = [(int(levels[i]), {}) for i in range(n)]
    for key in g:
        kg = g[key]
        if not isinstance(kg, h5py.Group):
            continue
        if "mean" in kg:
            cnt, mean, m2 = kg["n"][:n].astype(np.int64), kg["mean"][:n], kg["m2"][:n]
            for i in range(n):
                nodes[i][1][key] = Moments(cnt[i], mean[i], m2[i])
        else:
            counts = kg["counts"][:n].astype(np.int64)
            for i in range(n):
                nodes[i][1][key] = counts[i]
    return nodes


def _read_tree_per_node(g) -> list:
    """The tree as written before the stacked encoding: one group per node."""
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


def read_raw(path: str | Path, verify: bool = True) -> dict:
    """The scene text, provenance, merged state, samples and fields stored in ``path``.

    With ``verify`` every checksum is recomputed (:func:`grainstress.io.integrity.check_file`): the
    result's ``checksums`` is how many were verified (None: the file has none) and
    ``checksum_problems`` lists those that failed; :func:`grainstress.io.verify.check` refuses them.
    """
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
        version = _attr(f.attrs.get("layout_version", -1))
        version = version if isinstance(version, int) and not isinstance(version, bool) else repr(version)
        if version not in READ_LAYOUTS:
            raise ResultsFileError(f"{path} has output layout version {version}; this grainstress "
                                   f"reads layouts {', '.join(map(str, READ_LAYOUTS))} (written by another "
                                   f"code version)")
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
            tree_granules = _attr(f["merge_tree"].attrs.get("granules")) if "merge_tree" in f else None
            checked, problems = integrity.check_file(f) if verify else (None, [])
        except _READ_ERRORS as err:
            raise ResultsFileError(f"{path} is incomplete or corrupt: {_short(err)}") from None
    return {"attrs": attrs, "scene_toml": scene_toml, "state": state, "samples": samples, "fields": fields,
            "tree_nodes": tree_nodes, "tree_granules": tree_granules, "checksums": checked,
            "checksum_problems": problems}


# what h5py and NumPy raise on a file whose objects are missing, of the wrong kind or shape, or garbled
_READ_ERRORS = (KeyError, OSError, ValueError, TypeError, AttributeError, IndexError, RuntimeError, RecursionError)


def _short(err, limit: int = 300) -> str:
    text = str(err)
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _attr(v):
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    if isinstance(v, str) and v[:1] in "[{":
        try:
            return json.loads(v)
        except (ValueError, RecursionError):
            return v
    if isinstance(v, np.generic):
        return v.item()
    return v
