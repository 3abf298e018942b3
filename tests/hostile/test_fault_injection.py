"""Faults while writing: a full disk (ENOSPC) at the first and at a later write, a file-size limit
(RLIMIT_FSIZE, real EFBIG from the kernel, in a subprocess), a kill -9 in the middle of writing
OUT.partial, a second writer on the same file, and alterations that keep the invariants but not the
checksums.  In every case the run stops with a clean error and a non-zero status, no OUT.partial or
OUT.lock is left, and the previous file is intact (it verifies and resumes to the bits of an
uninterrupted run)."""
from __future__ import annotations

import errno
import os
import resource
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

import grainstress
from grainstress.io import ResultsFileError, hdf5
from grainstress.io.lock import writer_lock
from tests.hostile.helpers import ENV, TINY, assert_refused, cli, cli_subprocess


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def _uninterrupted():
    return grainstress.run(grainstress.Scene.from_toml_text(TINY), progress=False).dataset


def _same_as_uninterrupted(path):
    got, want = grainstress.open(path).dataset, _uninterrupted()
    for name in want.data_vars:
        np.testing.assert_array_equal(got[name].values, want[name].values, err_msg=name)


def _disk_full_at(monkeypatch, write_number: int) -> dict:
    """Make the ``write_number``-th write of a results image hit a full disk half-way through."""
    real, calls = hdf5._write_bytes, {"n": 0}

    def write(tmp, image):
        calls["n"] += 1
        if calls["n"] == write_number:
            real(tmp, image[: len(image) // 2])
            raise OSError(errno.ENOSPC, "No space left on device")
        real(tmp, image)

    monkeypatch.setattr(hdf5, "_write_bytes", write)
    return calls


def test_enospc_on_the_first_write(tmp_path, scene, monkeypatch):
    calls = _disk_full_at(monkeypatch, 1)
    result = cli("run", scene, "-o", tmp_path / "r.h5", "-q")
    assert calls["n"] == 1
    assert_refused(result, 2, ("cannot write results", "No space left on device"), tmp_path, {"tiny.toml"})


def test_enospc_on_a_later_write_keeps_the_previous_file(tmp_path, scene, monkeypatch):
    calls = _disk_full_at(monkeypatch, 3)       # the third batch's (an in-place update of the second's image)
    result = cli("run", scene, "-o", tmp_path / "r.h5", "-q")
    assert calls["n"] == 3
    assert_refused(result, 2, "No space left on device", tmp_path, {"tiny.toml", "r.h5"})
    assert cli("verify", tmp_path / "r.h5").exit_code == 0
    assert grainstress.open(tmp_path / "r.h5").completed == 64
    monkeypatch.undo()
    assert cli("run", scene, "-o", tmp_path / "r.h5", "-q", "--resume").exit_code == 0
    _same_as_uninterrupted(tmp_path / "r.h5")


def test_a_disk_without_room_is_refused_before_writing(tmp_path, scene, monkeypatch):
    import shutil

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=1000))
    written = _disk_full_at(monkeypatch, 0)     # counts writes; fails none
    result = cli("run", scene, "-o", tmp_path / "r.h5", "-q")
    assert written["n"] == 0                     # refused before a byte was written
    assert_refused(result, 2, ("needs", "has 1000 free"), tmp_path, {"tiny.toml"})


def _limited(limit: int):
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


def test_file_size_limit_is_refused_before_the_first_write(tmp_path, scene):
    r = cli_subprocess("run", scene, "-o", tmp_path / "r.h5", "-q", cwd=tmp_path, preexec=_limited(20_000))
    assert_refused(r, 2, ("file-size limit", "ulimit -f"), tmp_path, {"tiny.toml"})


# the CLI with the free-space and size-limit check switched off, so that the kernel's EFBIG itself
# reaches the writer (this is where h5py's own writes used to end in SIGSEGV, exit 139)
NO_PRECHECK = ("import sys\nfrom grainstress.io import hdf5\nhdf5._check_room = lambda path, size: None\n"
               "from grainstress.cli import main\nsys.argv = ['grainstress'] + sys.argv[1:]\nmain()\n")


# the tiny scene's first file is about 84 kB: cut in its superblock, and two-thirds through
@pytest.mark.parametrize("limit", [1024, 56_000])
def test_efbig_at_any_point_of_the_first_write_is_clean(tmp_path, scene, limit):
    r = subprocess.run([sys.executable, "-c", NO_PRECHECK, "run", str(scene), "-o", str(tmp_path / "r.h5"), "-q"],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120, preexec_fn=_limited(limit))
    assert r.returncode != -signal.SIGSEGV and r.returncode != 139
    assert_refused(r, 2, ("cannot write results", "File too large"), tmp_path, {"tiny.toml"})


def test_efbig_keeps_the_previous_file(tmp_path, scene):
    # a complete small file, then --overwrite with a scene whose file exceeds the limit
    out = tmp_path / "r.h5"
    assert cli("run", scene, "-o", out, "-q", "--set", "ensemble.realisations=32").exit_code == 0
    before = out.read_bytes()
    (tmp_path / "r.png").unlink()
    args = ["run", str(scene), "-o", str(out), "-q", "--overwrite", "--set", "silo.width=256"]
    r = subprocess.run([sys.executable, "-c", NO_PRECHECK, *args], cwd=tmp_path, env=ENV, capture_output=True,
                       text=True, timeout=120, preexec_fn=_limited(len(before) + 4096))
    assert_refused(r, 2, "File too large", tmp_path, {"tiny.toml", "r.h5"})
    assert out.read_bytes() == before


KILLER = """
import os, signal, sys
import grainstress
from grainstress.io import hdf5
real, n = hdf5._write_bytes, {"k": 0}
def dying(tmp, image):
    n["k"] += 1
    if n["k"] == 3:                     # the third batch: half its image written to OUT.partial, then kill -9
        real(tmp, image[: len(image) // 2])
        os.kill(os.getpid(), signal.SIGKILL)
    real(tmp, image)
hdf5._write_bytes = dying
grainstress.run(grainstress.Scene.from_toml_text(open(sys.argv[1]).read()), sys.argv[2], progress=False)
"""


def test_kill_while_writing_the_partial_file_loses_only_that_batch(tmp_path, scene):
    out = tmp_path / "r.h5"
    r = subprocess.run([sys.executable, "-c", KILLER, str(scene), str(out)], env=ENV, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stderr[-2000:]
    # the torn partial and the lock file of the killed run are left; the file is the second batch's
    assert {p.name for p in tmp_path.iterdir()} == {"tiny.toml", "r.h5", "r.h5.partial", "r.h5.lock"}
    assert grainstress.open(out).completed == 64
    assert cli("run", scene, "-o", out, "-q", "--resume").exit_code == 0     # the stale lock blocks nobody
    assert {p.name for p in tmp_path.iterdir()} == {"tiny.toml", "r.h5", "r.png"}
    _same_as_uninterrupted(out)


SLOW_WRITER = """
import sys, time
from pathlib import Path
import grainstress
scene = grainstress.Scene.from_toml_text(open(sys.argv[1]).read())
ready, go = Path(sys.argv[3]), Path(sys.argv[3] + ".go")
def hold(res):
    if res.completed == 32:             # the first batch is written and the lock is held:
        ready.touch()                   # wait until the test has tried its second writers
        deadline = time.monotonic() + 120
        while not go.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
grainstress.run(scene, sys.argv[2], progress=False, on_batch=hold)
"""


def test_a_second_writer_is_refused_at_once_and_changes_nothing(tmp_path, tmp_path_factory, scene):
    out, ready = tmp_path / "r.h5", tmp_path_factory.mktemp("signal") / "ready"
    first = subprocess.Popen([sys.executable, "-c", SLOW_WRITER, str(scene), str(out), str(ready)], env=ENV,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not ready.exists():
            assert first.poll() is None and time.monotonic() < deadline, first.communicate()
            time.sleep(0.05)
        for flag in (None, "--overwrite", "--resume"):      # while the first run waits after its first batch
            t0 = time.monotonic()
            second = cli("run", scene, "-o", out, "-q", *([flag] if flag else []))
            assert time.monotonic() - t0 < 5, flag                          # refused at once, not after a wait
            assert second.exit_code == 2 and "being written by another run" in second.output, (flag, second.output)
            assert f"process {first.pid}" in second.output and "Traceback" not in second.output
        assert first.poll() is None                                         # it was held all along
    finally:
        ready.with_name(ready.name + ".go").touch()
        stdout, stderr = first.communicate(timeout=120)
    assert first.returncode == 0, stderr[-2000:]
    assert {p.name for p in tmp_path.iterdir()} == {"tiny.toml", "r.h5"}   # no lock, no partial left
    _same_as_uninterrupted(out)                                          # nothing of the second runs in it


def test_two_writers_in_one_process_exclude_each_other(tmp_path):
    out = tmp_path / "r.h5"
    with writer_lock(out):
        with pytest.raises(ResultsFileError, match="being written by another run"):
            grainstress.run(grainstress.Scene.from_toml_text(TINY), out, progress=False)
        assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_a_consistent_alteration_of_state_and_tree_is_caught_by_the_checksums(tmp_path):
    # change a merge-tree mean and the stored mean alike: every invariant still holds (finite, the
    # state is the merge of the tree), only the checksums see it
    out = tmp_path / "r.h5"
    grainstress.run(grainstress.Scene.from_toml_text(TINY), out, progress=False)
    with h5py.File(out, "r+") as f:
        n = int(f["merge_tree"].attrs["nodes"])
        assert n == 2                                   # 3 granules: blocks of 2 and 1
        for name in ("merge_tree/profile/mean",):
            d = f[name]
            a = d[()]
            a[:n, 2] += 0.25
            d[...] = a
        from grainstress.observables.moments import MergeTree
        nodes = hdf5._read_tree(f["merge_tree"])
        f["profile_mean"][...] = MergeTree(nodes, 3).result()["profile"].mean
    result = cli("verify", out)
    assert result.exit_code == 1, result.output
    assert "merge_tree/profile/mean: checksum mismatch" in result.output
    for command in ("plot", "compare"):
        assert cli(command, out, "-o", tmp_path / "f.png").exit_code == 2
    assert not (tmp_path / "f.png").exists()


def test_nothing_is_left_by_a_run_that_succeeds(tmp_path, scene):
    assert cli("run", scene, "-o", tmp_path / "r.h5", "-q").exit_code == 0
    assert {p.name for p in tmp_path.iterdir()} == {"tiny.toml", "r.h5", "r.png"}
    assert os.stat(tmp_path / "r.h5").st_size > 0


def test_full_disk_while_writing_a_sweep_file_is_clean_and_resumable(tmp_path, monkeypatch):
    """The sweep file goes through the results files' writer (built in memory, then plain I/O): a full disk
    met while it is written is a one-line error naming the file, not a crash in HDF5's disk driver; the
    points already run stay in ``OUT.parts`` and ``--resume`` finishes the sweep."""
    from tests.sweep._helpers import scene as sweep_scene

    toml = tmp_path / "three_leg.toml"
    toml.write_text(sweep_scene().to_toml())
    real, calls = hdf5._write_bytes, {"sweep": 0}

    def write(tmp, image):
        if tmp.name.startswith("s.h5") and tmp.parent == tmp_path:      # the sweep file, not a point's
            calls["sweep"] += 1
            real(tmp, image[: len(image) // 2])
            raise OSError(errno.ENOSPC, "No space left on device")
        real(tmp, image)

    monkeypatch.setattr(hdf5, "_write_bytes", write)
    args = ("sweep", toml, "--vary", "model.p.p_max=0.5:1.0:2", "-o", tmp_path / "s.h5", "-q")
    result = cli(*args)
    assert calls["sweep"] >= 1            # the write after the first point, and the retry on the way out
    assert_refused(result, 2, ("s.h5", "No space left on device"), tmp_path, {"three_leg.toml", "s.h5.parts"})
    monkeypatch.undo()
    assert cli(*args, "--resume").exit_code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.h5", "three_leg.toml"]
