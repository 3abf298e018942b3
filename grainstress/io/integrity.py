"""Checksums of a results file's content, written with it and verified whenever it is read.

Every dataset carries the attribute ``sha256``: the SHA-256 of its dtype, shape and bytes (C
order, as stored; for the string dataset ``scene_toml``, of its UTF-8 text).  A merge-tree
dataset (``merge_tree/...``) is checksummed over its first ``nodes`` rows only, the rows that
hold the tree: the SHA-256 of its dtype, row shape, row count and the SHA-256 of each row, so that
the writer rehashes only the rows it rewrites (a node's rows never change) and spare zero rows
past the nodes do not enter.  The root attribute ``attrs_sha256`` covers the root attributes
that reading depends on (:data:`COVERED`: the format, the layout and the counts) and the merge
tree's (``encoding``, ``granules``, ``nodes``); provenance text (times, revisions, hosts) is not
covered.  All of them are written in the same atomic rename as the data
(:mod:`grainstress.io.hdf5`), so a file's checksums always describe that file.

They catch silent corruption (a flipped bit, a torn copy, a value edited by hand); they are not
a signature: whoever can write the file can also recompute them.  Files written before checksums
existed have no ``attrs_sha256``; they are read, with the invariants of
:mod:`grainstress.io.verify` checked, and ``grainstress verify`` says they carry no checksums.
"""
from __future__ import annotations

import hashlib

import h5py
import numpy as np

ATTR = "sha256"                   # on every dataset
ROOT_ATTR = "attrs_sha256"        # on the root group: COVERED and the merge tree's TREE_COVERED
COVERED = ("format", "layout_version", "realisations_completed", "site_updates")
TREE_COVERED = ("encoding", "granules", "nodes")
TREE = "merge_tree"


def encode(hexdigest: str) -> np.bytes_:
    """The attribute value of a digest: 64 ASCII bytes (fixed length, so that an in-place update of
    the attribute rewrites it where it is and the file does not grow)."""
    return np.bytes_(hexdigest.encode("ascii"))


def array_digest(values) -> str:
    """SHA-256 of an array's dtype, shape and C-order bytes."""
    a = np.asarray(values)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(np.ascontiguousarray(a).reshape(-1).view(np.uint8))
    return h.hexdigest()


def text_digest(text: str | bytes) -> str:
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def row_digest(row: np.ndarray) -> bytes:
    """SHA-256 (raw 32 bytes) of one merge-tree row's C-order bytes."""
    return hashlib.sha256(np.ascontiguousarray(row).reshape(-1).view(np.uint8)).digest()


def tree_digest(dtype: str, row_shape: tuple, rows: list[bytes]) -> str:
    """Digest of a merge-tree dataset from the :func:`row_digest` of its first ``nodes`` rows."""
    h = hashlib.sha256(f"{dtype}{tuple(row_shape)}{len(rows)}".encode())
    for r in rows:
        h.update(r)
    return h.hexdigest()


def _canon(v) -> bytes:
    if v is None:
        return b"-"
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    if isinstance(v, str):
        return b"s" + v.encode()
    a = np.asarray(v)
    return b"n" + a.dtype.str.encode() + repr(a.shape).encode() + a.tobytes()


def attrs_digest(root: dict, tree: dict | None) -> str:
    """Digest of the covered root attributes and (when there is a merge tree) the tree's attributes,
    from their values as written (Python or NumPy numbers, strings) or as read back."""
    h = hashlib.sha256()
    for k in COVERED:
        h.update(k.encode() + b"=" + _canon(root.get(k)) + b";")
    if tree is not None:
        for k in TREE_COVERED:
            h.update(b"tree." + k.encode() + b"=" + _canon(tree.get(k)) + b";")
    return h.hexdigest()


def dataset_digest(name: str, d: h5py.Dataset, nodes: int | None) -> str:
    """The digest of dataset ``d`` (path ``name``) computed from what the file holds."""
    if h5py.check_string_dtype(d.dtype) is not None:
        v = d[()]
        return text_digest(v if isinstance(v, bytes) else str(v))
    if name.startswith(TREE + "/") and nodes is not None:
        rows = d[:nodes] if d.ndim else d[()]
        return tree_digest(d.dtype.str, d.shape[1:], [row_digest(r) for r in rows])
    return array_digest(d[()])


def check_file(f: h5py.File) -> tuple[int | None, list[str]]:
    """Verify every checksum of the open file ``f``.

    Returns ``(checked, problems)``: ``checked`` is the number of checksums verified, or None for a
    file written without checksums; ``problems`` names every dataset or attribute set that fails.
    """
    if ROOT_ATTR not in f.attrs:
        return None, []
    problems, checked = [], 0
    tree = f[TREE] if TREE in f and isinstance(f[TREE], h5py.Group) else None
    nodes = None
    if tree is not None and tree.attrs.get("encoding") is not None:
        try:
            nodes = int(tree.attrs["nodes"])
        except (KeyError, TypeError, ValueError):
            problems.append(f"{TREE}: its 'nodes' attribute is missing or not a number")
    want = _decode(f.attrs[ROOT_ATTR])
    got = attrs_digest(dict(f.attrs), dict(tree.attrs) if tree is not None else None)
    checked += 1
    if want != got:
        problems.append(f"root attributes ({', '.join(COVERED)}"
                        f"{', merge_tree attributes' if tree is not None else ''}): checksum mismatch")
    datasets = []                     # one pass over the file: h5py lookups cost ~0.5 ms each
    f.visititems(lambda name, obj: datasets.append((name, obj)) if isinstance(obj, h5py.Dataset) else None)
    for name, d in datasets:
        stored = _read_digest(d)
        if stored is None:
            problems.append(f"{name}: no checksum (every dataset of this file should have one)")
            continue
        checked += 1
        try:
            ok = _decode(stored) == dataset_digest(name, d, nodes)
        except (OSError, ValueError, TypeError) as err:
            problems.append(f"{name}: unreadable ({err})")
            continue
        if not ok:
            problems.append(f"{name}: checksum mismatch (the stored values were altered or corrupted)")
    return checked, problems


def _read_digest(d: h5py.Dataset):
    """The ``sha256`` attribute of ``d`` (None if it has none), read through the low-level API: twice as
    fast as ``d.attrs`` for the 64-byte strings this module writes."""
    if not h5py.h5a.exists(d.id, ATTR.encode()):
        return None
    try:
        buf = np.empty((), dtype="S64")
        h5py.h5a.open(d.id, ATTR.encode()).read(buf)
        return buf[()]
    except (TypeError, ValueError, OSError):        # not the type written here: let the comparison say so
        return d.attrs[ATTR]


def _decode(v) -> str:
    if isinstance(v, np.ndarray) and v.shape == ():
        v = v[()]
    return v.decode("ascii", "replace") if isinstance(v, bytes) else str(v)
