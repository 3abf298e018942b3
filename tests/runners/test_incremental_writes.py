"""The per-batch results file written by in-place updates of a copy (grainstress.io.hdf5.ResultsWriter).

Between its full writes the runner copies the last file, overwrites in place what changed and
renames it over the old one.  These tests check that such a file holds exactly what a full write of
the same results holds (so resuming from it is resuming from a full write), that it does not grow
from batch to batch, that a kill -9 in the middle of an update loses only that batch, that a file
whose completed count and merge tree disagree is refused, and that files with the earlier
one-group-per-node merge tree still resume.  Every comparison is exact: the file stores the merged
state bit for bit, so there is no tolerance.
"""
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import grainstress
from grainstress.io import ResultsFileError, hdf5
from grainstress.observables.moments import Moments

SCENE = dict(silo={"width": 24, "height": 12}, ensemble={"realisations": 416, "seed": 5, "batch": 32},
             observe={"depths": [4, 12], "histogram": {"bins": 12, "u_max": 4.0},
                      "response": {"depths": [6, 12], "samples": 2}, "correlation": {"max_lag": 5}})


def _contents(path) -> dict:
    """Every dataset (values, dtype) and attribute of an HDF5 file, by path; root attributes under '/'."""
    out = {}
    with h5py.File(path, "r") as f:
        out["/"] = {k: v for k, v in f.attrs.items()}

        def visit(name, obj):
            attrs = {k: v for k, v in obj.attrs.items() if k not in ("DIMENSION_LIST", "REFERENCE_LIST")}
            if isinstance(obj, h5py.Dataset):
                out[name] = (obj[()], obj.dtype, attrs, [d.label for d in obj.dims] if obj.ndim else [])
            else:
                out[name] = attrs

        f.visititems(visit)
    return out


def _same_value(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and (
            np.array_equal(a, b, equal_nan=True) if a.dtype.kind in "fc" else np.array_equal(a, b))
    return a == b or (a != a and b != b)


def assert_same_contents(updated, full):
    """``updated`` (in place) holds what ``full`` (a full write) holds; its merge tree may have spare
    zero rows past the nodes (levels -1), the only difference a full write is allowed."""
    a, b = _contents(updated), _contents(full)
    assert set(a) == set(b), set(a) ^ set(b)
    n = int(a["merge_tree"]["nodes"])
    for name in a:
        if isinstance(a[name], dict):
            assert a[name].keys() == b[name].keys(), name
            for k in a[name]:
                assert _same_value(a[name][k], b[name][k]), (name, k, a[name][k], b[name][k])
            continue
        (va, da, aa, la), (vb, db, ab, lb) = a[name], b[name]
        assert da == db and la == lb, name
        assert aa.keys() == ab.keys() and all(_same_value(aa[k], ab[k]) for k in aa), name
        if name.startswith("merge_tree/"):
            assert vb.shape[0] == n and va.shape[0] >= n, name
            spare = va[n:]
            assert (spare == (-1 if name == "merge_tree/levels" else 0)).all(), f"{name}: spare rows not cleared"
            va = va[:n]
        assert _same_value(va, vb), name


def test_in_place_updates_hold_what_a_full_write_holds(scene_factory, tmp_path, monkeypatch):
    # 13 batches of one granule each: the merge tree's node count goes up and down (1 2 2 3 2 3 3 ...)
    s = scene_factory(**SCENE)
    out, full = tmp_path / "r.h5", tmp_path / "full.h5"
    writers, kinds, sizes = [], [], []
    real_init, real_write = hdf5.ResultsWriter.__init__, hdf5.ResultsWriter.write

    def init(self, path):
        real_init(self, path)
        writers.append(self)

    def write(self, res):
        kinds.append(real_write(self, res))
        return kinds[-1]

    monkeypatch.setattr(hdf5.ResultsWriter, "__init__", init)
    monkeypatch.setattr(hdf5.ResultsWriter, "write", write)

    def check(res):
        sizes.append(out.stat().st_size)
        if kinds[-1] == "update":
            hdf5.write(res, full)
            assert_same_contents(out, full)
            back = grainstress.open(out).dataset       # and it reads back as what the run holds
            ref = res.dataset
            for name in ref.data_vars:
                np.testing.assert_array_equal(back[name].values, ref[name].values, err_msg=name)

    grainstress.run(s, out, on_batch=check)
    assert kinds[0] == "full" and kinds[-1] == "full" and kinds.count("update") == 11, kinds
    assert writers[0].updates == 11
    # an update rewrites in place: the file keeps the size of the full write before it (no leaked space)
    assert len(set(sizes[:-1])) == 1, sizes
    assert not (tmp_path / "r.h5.partial").exists()


def test_final_file_does_not_depend_on_the_batches_or_on_resuming(scene_factory, tmp_path):
    # the whole file, merge tree included, not only the variables: the final write is a full one
    s = scene_factory(**{**SCENE, "ensemble": {**SCENE["ensemble"], "realisations": 200}})
    grainstress.run(s, tmp_path / "a.h5")
    grainstress.run(s, tmp_path / "b.h5", **{"ensemble.batch": 96})
    from tests.conftest import run_interrupted
    run_interrupted(s, tmp_path / "c.h5", batches=3)
    grainstress.run(s, tmp_path / "c.h5", resume=True)
    # what may differ: the run's own timing and batch size, and the checkout's revision (other
    # people commit while the suite runs)
    for other in ("b.h5", "c.h5"):
        varying = ("wall_time_s", "batch_size", "git_revision")
        ref, got = _contents(tmp_path / "a.h5"), _contents(tmp_path / other)
        if other == "b.h5":        # ensemble.batch is part of the scene
            ref.pop("scene_toml"), got.pop("scene_toml")
            varying += ("scene_sha256",)
        assert set(got) == set(ref), (other, set(got) ^ set(ref))
        for name in ref:
            if isinstance(ref[name], dict):
                keys = {k for k in ref[name] if k not in varying}
                assert keys == {k for k in got[name] if k not in varying}, (other, name)
                assert all(_same_value(ref[name][k], got[name][k]) for k in keys), (other, name)
            else:
                (va, da, aa, la), (vb, db, ab, lb) = ref[name], got[name]
                assert da == db and la == lb and aa.keys() == ab.keys(), (other, name)
                assert all(_same_value(aa[k], ab[k]) for k in aa), (other, name)
                assert _same_value(va, vb), (other, name)


KILL_SCENE = """
name = "killed-mid-update"
[silo]
width = 32
height = 24
[ensemble]
realisations = 192
seed = 11
batch = 32
[observe]
depths = [8, 24]
histogram = { bins = 10, u_max = 4.0 }
response = { depths = [24], samples = 2 }
correlation = { max_lag = 3 }
[run]
backend = "numpy"
"""

# runs the scene into OUT and kills itself with SIGKILL in the middle of the third batch's in-place
# update: after the copy and the first two dataset writes into OUT.partial, before the rename
KILLER = """
import os, signal, sys
import grainstress
from grainstress.io import hdf5

real_update, real_overwrite = hdf5._update, hdf5._overwrite
writes = {"n": 0}

def dying_overwrite(*a, **k):
    writes["n"] += 1
    if writes["n"] == 3:
        os.kill(os.getpid(), signal.SIGKILL)
    return real_overwrite(*a, **k)

def update(f, res, *a):
    if res.completed == 96:
        hdf5._overwrite = dying_overwrite
    return real_update(f, res, *a)

hdf5._update = update
grainstress.run(grainstress.Scene.from_toml_text(open(sys.argv[1]).read()), sys.argv[2], progress=False)
"""


def test_kill_during_an_in_place_update_loses_only_that_batch(tmp_path):
    scene_file, out = tmp_path / "s.toml", tmp_path / "part.h5"
    scene_file.write_text(KILL_SCENE)
    killer = tmp_path / "killer.py"
    killer.write_text(KILLER)
    # this checkout's grainstress, not an installed copy, in both subprocesses
    env = {**os.environ, "PYTHONPATH": str(Path(grainstress.__file__).resolve().parents[1])}
    r = subprocess.run([sys.executable, str(killer), str(scene_file), str(out)], capture_output=True, text=True,
                       timeout=300, env=env)
    assert r.returncode == -signal.SIGKILL, r.stderr[-2000:]
    # the third batch died half-written in the in-memory copy (grainstress.io.hdf5 builds the image in
    # memory), so nothing of it reached the disk; the file is the second batch's, intact: it holds
    # what a run of those 64 realisations holds (granules make a prefix of a run a run of its own).
    # A kill while the image is being written to OUT.partial: tests/hostile/test_fault_injection.py
    assert not (tmp_path / "part.h5.partial").exists()
    kept = grainstress.open(out)
    assert kept.completed == 64
    first64 = grainstress.run(grainstress.Scene.from_toml_text(KILL_SCENE), **{"ensemble.realisations": 64}).dataset
    for name in first64.data_vars:
        np.testing.assert_array_equal(kept.dataset[name].values, first64[name].values, err_msg=name)
    cmd = [sys.executable, "-m", "grainstress", "run", str(scene_file), "-o", str(out), "-q", "--resume"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert not (tmp_path / "part.h5.partial").exists()
    resumed = grainstress.open(out).dataset
    full = grainstress.run(grainstress.Scene.from_toml_text(KILL_SCENE)).dataset
    assert resumed.attrs["realisations_completed"] == 192
    for name in full.data_vars:
        np.testing.assert_array_equal(resumed[name].values, full[name].values, err_msg=name)


def _interrupted_file(scene_factory, tmp_path, batches=3):
    from tests.conftest import run_interrupted
    s = scene_factory(**SCENE)
    run_interrupted(s, tmp_path / "part.h5", batches=batches)
    return s, tmp_path / "part.h5"


def test_a_count_that_disagrees_with_the_merge_tree_is_refused(scene_factory, tmp_path):
    s, part = _interrupted_file(scene_factory, tmp_path)
    with h5py.File(part, "a") as f:           # 96 done, but the file says 128: a whole number of granules
        f.attrs["realisations_completed"] = 128
    with pytest.raises(ResultsFileError, match="merge tree holds 3 granules.*128 completed.*cannot be resumed"):
        grainstress.run(s, part, resume=True)


def test_a_merge_tree_that_is_not_a_binary_counter_is_refused(scene_factory, tmp_path):
    s, part = _interrupted_file(scene_factory, tmp_path)
    with h5py.File(part, "a") as f:           # 3 granules: blocks of 2 and 1; make them 1 and 2
        lv = f["merge_tree/levels"]
        lv[:2] = [0, 1]
    with pytest.raises(ResultsFileError, match="incomplete or corrupt.*not a binary counter"):
        grainstress.run(s, part, resume=True)


def test_a_file_with_the_per_node_merge_tree_still_resumes(scene_factory, tmp_path):
    # rewrite the stacked tree of an interrupted run as the earlier layout wrote it (node_000, ...)
    s, part = _interrupted_file(scene_factory, tmp_path)
    nodes = hdf5.read_raw(part)["tree_nodes"]
    assert len(nodes) == 2
    with h5py.File(part, "a") as f:
        granules = int(f["merge_tree"].attrs["granules"])
        del f["merge_tree"]
        g = f.create_group("merge_tree")
        g.attrs["granules"] = granules
        f.attrs["layout_version"] = 2          # as the earlier code stamped it
        del f.attrs["attrs_sha256"]            # nor did it store checksums (grainstress.io.integrity)
        f.visititems(lambda name, obj: obj.attrs.__delitem__("sha256") if "sha256" in obj.attrs else None)
        for i, (level, node) in enumerate(nodes):
            ng = g.create_group(f"node_{i:03d}")
            ng.attrs["level"] = level
            for key, v in node.items():
                if isinstance(v, Moments):
                    ng[f"{key}/n"], ng[f"{key}/mean"], ng[f"{key}/m2"] = np.broadcast_to(v.n, v.mean.shape), v.mean, v.m2
                else:
                    ng[f"{key}/counts"] = v
    resumed = grainstress.run(s, part, resume=True).dataset
    full = grainstress.run(s).dataset
    for name in full.data_vars:
        np.testing.assert_array_equal(resumed[name].values, full[name].values, err_msg=name)
    with h5py.File(part, "r") as f:            # the resumed run wrote the current layout
        assert f["merge_tree"].attrs["encoding"] == hdf5.TREE_ENCODING
        assert f.attrs["layout_version"] == 3


def test_a_file_replaced_between_batches_is_written_whole(scene_factory, tmp_path):
    # the writer never patches a file it did not leave there: here another file takes the name
    s = scene_factory(**SCENE)
    out = tmp_path / "r.h5"
    kinds = []
    real_write = hdf5.ResultsWriter.write

    def write(self, res):
        kinds.append(real_write(self, res))
        return kinds[-1]

    def swap(res):
        if res.completed == 96:
            shutil.copyfile(out, tmp_path / "copy.h5")
            os.replace(tmp_path / "copy.h5", out)     # same bytes, another file

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(hdf5.ResultsWriter, "write", write)
        grainstress.run(s, out, on_batch=swap)
    assert kinds[:5] == ["full", "update", "update", "full", "update"], kinds
