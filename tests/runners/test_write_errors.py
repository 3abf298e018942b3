"""A full disk or an unwritable path gives a clear error; the previous file survives."""
import errno
import shutil

import h5py
import pytest

import grainstress
from grainstress.io import ResultsFileError


# (realisations, where the second batch's write fails): with 64 realisations the second batch is
# the last, a full write ("w"); with 96 it is an in-place update of a copy, which can fail in the
# copy or in opening the copy for writing ("r+")
@pytest.mark.parametrize("realisations, fail", [(64, "w"), (96, "r+"), (96, "copy")])
def test_full_disk_gives_clear_error_and_keeps_previous_file(scene_factory, tmp_path, monkeypatch,
                                                            realisations, fail):
    s = scene_factory(ensemble={"realisations": realisations, "batch": 32})
    out = tmp_path / "r.h5"
    real_file, real_copy = h5py.File, shutil.copyfile
    calls = {"n": 0}

    def full_disk(what):
        if what == fail:
            calls["n"] += 1
            if calls["n"] == (2 if fail == "w" else 1):   # the second batch's write hits a full disk
                raise OSError(errno.ENOSPC, "No space left on device")

    def flaky_file(name, mode="r", *a, **k):
        full_disk(mode)
        return real_file(name, mode, *a, **k)

    def flaky_copy(*a, **k):
        full_disk("copy")
        return real_copy(*a, **k)

    monkeypatch.setattr(h5py, "File", flaky_file)
    monkeypatch.setattr(shutil, "copyfile", flaky_copy)
    with pytest.raises(ResultsFileError, match="No space left on device"):
        grainstress.run(s, out)
    monkeypatch.setattr(h5py, "File", real_file)
    monkeypatch.setattr(shutil, "copyfile", real_copy)
    assert calls["n"] >= 1                             # the failure was injected where intended
    assert grainstress.open(out).completed == 32       # the first batch is intact
    assert not (tmp_path / "r.h5.partial").exists()


def test_unwritable_path_gives_clear_error(scene_factory, tmp_path):
    # a regular file where the folder should be: cannot be written by anyone, root included
    blocker = tmp_path / "blocker"
    blocker.write_text("")
    with pytest.raises(ResultsFileError, match="cannot write results"):
        grainstress.run(scene_factory(), blocker / "r.h5")


def test_scene_cannot_write_outside_the_given_path(tmp_path, monkeypatch):
    # the only path a scene influences is the default output NAME.h5, and names cannot hold separators
    with pytest.raises(grainstress.SceneError, match="no path separators"):
        grainstress.Scene.from_dict({"name": "sub/../../x", "silo": {"width": 4, "height": 2},
                                     "ensemble": {"realisations": 1}})
