"""A full disk or an unwritable path gives a clear error; the previous file survives."""
import errno

import pytest

import grainstress
from grainstress.io import ResultsFileError, hdf5


# (realisations, which write fails): the first batch's (nothing to keep), with 64 realisations the
# second batch's, the last, a full write, and with 96 the second batch's, an in-place update of the
# previous file's image.  The disk fills half-way through writing OUT.partial.
@pytest.mark.parametrize("realisations, fail", [(64, 1), (64, 2), (96, 2)])
def test_full_disk_gives_clear_error_and_keeps_previous_file(scene_factory, tmp_path, monkeypatch,
                                                            realisations, fail):
    s = scene_factory(ensemble={"realisations": realisations, "batch": 32})
    out = tmp_path / "r.h5"
    real = hdf5._write_bytes
    calls = {"n": 0}

    def full_disk(tmp, image):
        calls["n"] += 1
        if calls["n"] == fail:
            real(tmp, image[: len(image) // 2])
            raise OSError(errno.ENOSPC, "No space left on device")
        real(tmp, image)

    monkeypatch.setattr(hdf5, "_write_bytes", full_disk)
    with pytest.raises(ResultsFileError, match="No space left on device"):
        grainstress.run(s, out)
    assert calls["n"] == fail                          # the failure was injected where intended
    if fail == 1:
        assert not out.exists()                        # nothing was completed: no file at all
    else:
        assert grainstress.open(out).completed == 32   # the first batch is intact
    assert sorted(p.name for p in tmp_path.iterdir()) == (["r.h5"] if fail > 1 else [])   # no partial, no lock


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
