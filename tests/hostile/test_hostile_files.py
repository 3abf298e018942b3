"""Corrupted and tampered results files: ``verify`` (exit 1), ``plot``, ``compare`` and ``run --resume``
(exit 2) refuse every one, naming the dataset, attribute or check that failed, without a traceback,
without writing anything (the file keeps its bytes) and without leaving a stray file.

The file is an interrupted run of the tiny scene (64 of 96 realisations), so that ``--resume`` would
otherwise go on from it; each case alters a copy with h5py (or its raw bytes).  What catches each
alteration is in grainstress/io/verify.py (invariants) and grainstress/io/integrity.py (checksums).
"""
from __future__ import annotations

import h5py
import numpy as np
import pytest

import grainstress
from tests.hostile.helpers import TINY, assert_refused, cli

OTHER_SCENE = TINY.replace("seed = 3", "seed = 4")


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """Results of the tiny scene interrupted after 2 of its 3 batches (64 realisations)."""
    path = tmp_path_factory.mktemp("interrupted") / "r.h5"
    count = {"n": 0}

    def stop(res):
        count["n"] += 1
        if count["n"] == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        grainstress.run(grainstress.Scene.from_toml_text(TINY), path, on_batch=stop, progress=False)
    assert grainstress.open(path).completed == 64
    return path


def _set(name, index, value):
    def tamper(f):
        d = f[name]
        a = d[()]
        a[index] = value
        d[...] = a
    return tamper


def _attr(name, value, group="/"):
    def tamper(f):
        f[group].attrs[name] = value
    return tamper


def _replace(name, data, **kw):
    def tamper(f):
        attrs = dict(f[name].attrs)
        del f[name]
        d = f.create_dataset(name, data=data, **kw)
        for k, v in attrs.items():
            if k not in ("DIMENSION_LIST", "REFERENCE_LIST"):
                d.attrs[k] = v
    return tamper


def _delete(name):
    def tamper(f):
        del f[name]
    return tamper


def _delete_attr(name, attr):
    def tamper(f):
        del f[name].attrs[attr]
    return tamper


def _scene_text(text):
    return _replace("scene_toml", text, dtype=h5py.string_dtype())


TAMPERS = [
    # (id, alteration, what the message names)
    ("profile-mean-nan", _set("profile_mean", 0, np.nan), "profile"),
    ("profile-mean-inf", _set("profile_mean", 3, np.inf), "profile"),
    ("tree-mean-nan", _set("merge_tree/profile/mean", (0, 0), np.nan), "merge_tree/profile"),
    ("tree-mean-altered", _set("merge_tree/profile/mean", (0, 2), 123.0), "profile"),
    ("tree-counts-negative", _set("merge_tree/profile/n", (0, 1), -5), "negative counts"),
    ("hist-counts-negative", _set("hist_counts", (0, 0), -1), "hist_counts"),
    ("tree-hist-counts-negative", _set("merge_tree/hist_counts/counts", (0, 0, 0), -3), "merge_tree/hist_counts"),
    ("completed-5000", _attr("realisations_completed", 5000), "realisations_completed: must be in [0, 96]"),
    ("completed-negative", _attr("realisations_completed", -64), "realisations_completed: must be in [0, 96]"),
    ("completed-string", _attr("realisations_completed", "64"), "realisations_completed: must be an integer"),
    ("completed-float", _attr("realisations_completed", 64.0), "realisations_completed: must be an integer"),
    ("completed-bool", _attr("realisations_completed", True), "realisations_completed: must be an integer"),
    ("completed-128", _attr("realisations_completed", 128), "realisations_completed: must be in [0, 96]"),
    ("completed-96", _attr("realisations_completed", 96), "merge tree holds 2 granules"),
    ("completed-33", _attr("realisations_completed", 33), "not a whole number of granules"),
    ("altered-profile-var", _set("profile_var", 1, 7.0), "profile_var: checksum mismatch"),
    ("altered-hist-density", _set("hist_density", (1, 2), 0.5), "hist_density: checksum mismatch"),
    ("altered-correlation", _set("correlation", (0, 1), 0.0), "correlation: checksum mismatch"),
    ("altered-depth-coordinate", _set("depth", 0, 99), "depth: checksum mismatch"),
    ("altered-sample", _set("response_samples", (0, 0, 3), 1e9), "response_samples: checksum mismatch"),
    ("sample-index", _set("sample", 0, 999), "response_samples: realisation 999"),
    ("scene-garbage", _scene_text("not [toml"), "scene_toml: the stored scene is invalid"),
    ("scene-invalid", _scene_text(TINY.replace("width = 16", "width = 0")), "scene_toml: the stored scene is invalid"),
    ("scene-other", _scene_text(OTHER_SCENE), "scene_sha256"),
    ("scene-numeric", _replace("scene_toml", 5), "incomplete or corrupt"),
    ("scene-sha-altered", _attr("scene_sha256", "0" * 64), "scene_sha256"),
    ("precision-altered", _attr("precision", "float32"), "precision"),
    ("seed-altered", _attr("seed", 99), "seed"),
    ("missing-profile-m2", _delete("profile_m2"), "profile_m2"),
    ("missing-merge-tree", _delete("merge_tree"), "merge tree holds 0 granules"),
    ("profile-shorter", _replace("profile_mean", np.zeros(4)), "profile"),
    ("layout-string", _attr("layout_version", "x"), "layout version"),
    ("layout-999", _attr("layout_version", 999), "layout version 999"),
    ("format-removed", _delete_attr("/", "format"), "not a grainstress results file"),
    ("tree-nodes-99", _attr("nodes", 99, "merge_tree"), "not a binary counter"),
    ("tree-levels-altered", _set("merge_tree/levels", slice(0, 1), 0), "merge tree holds 1 granules"),
    ("tree-granules-attr", _attr("granules", 7, "merge_tree"), "'granules' attribute"),
    ("checksum-removed", _delete_attr("profile_mean", "sha256"), "profile_mean: no checksum"),
    ("root-checksum-altered", _attr("attrs_sha256", np.bytes_(b"0" * 64)), "root attributes"),
    ("site-updates-altered", _attr("site_updates", 1), "root attributes"),
]

COMMANDS = [("verify", 1), ("plot", 2), ("compare", 2), ("resume", 2)]


def _invoke(command: str, path, folder):
    if command == "resume":
        (folder / "tiny.toml").write_text(TINY)
        return cli("run", folder / "tiny.toml", "-o", path, "-q", "--resume")
    return cli(command, path, "-o", folder / "fig.png") if command != "verify" else cli("verify", path)


@pytest.mark.parametrize("command, code", COMMANDS, ids=[c[0] for c in COMMANDS])
@pytest.mark.parametrize("tamper, names", [t[1:] for t in TAMPERS], ids=[t[0] for t in TAMPERS])
def test_tampered_file_is_refused(tmp_path, interrupted, tamper, names, command, code):
    path = tmp_path / "r.h5"
    path.write_bytes(interrupted.read_bytes())
    with h5py.File(path, "r+") as f:
        tamper(f)
    before = path.read_bytes()
    result = _invoke(command, path, tmp_path)
    expected = {"r.h5"} | ({"tiny.toml"} if command == "resume" else set())
    assert_refused(result, code, names, tmp_path, expected)
    assert path.read_bytes() == before


def _data_offset(path, name) -> int:
    with h5py.File(path, "r") as f:
        return f[name].id.get_offset()


RAW = [
    # (id, how the bytes are damaged, what the message names)
    ("flip-byte-in-profile-mean", lambda b, p: _flip(b, _data_offset(p, "profile_mean") + 3), "profile"),
    ("flip-byte-in-tree-m2", lambda b, p: _flip(b, _data_offset(p, "merge_tree/profile/m2") + 9), "profile"),
    ("flip-byte-in-hist-sem", lambda b, p: _flip(b, _data_offset(p, "hist_u_sem") + 1), "hist_u_sem"),
    ("truncated-half", lambda b, p: b[: len(b) // 2], "corrupt or truncated"),
    ("truncated-to-superblock", lambda b, p: b[:96], "corrupt or truncated"),
    ("zeros-over-the-start", lambda b, p: bytes(512) + b[512:], "not a readable HDF5 file"),
]


def _flip(data: bytes, at: int) -> bytes:
    return data[:at] + bytes([data[at] ^ 0x40]) + data[at + 1:]


@pytest.mark.parametrize("command, code", COMMANDS, ids=[c[0] for c in COMMANDS])
@pytest.mark.parametrize("damage, names", [r[1:] for r in RAW], ids=[r[0] for r in RAW])
def test_damaged_bytes_are_refused(tmp_path, interrupted, damage, names, command, code):
    path = tmp_path / "r.h5"
    path.write_bytes(damage(interrupted.read_bytes(), interrupted))
    before = path.read_bytes()
    result = _invoke(command, path, tmp_path)
    expected = {"r.h5"} | ({"tiny.toml"} if command == "resume" else set())
    assert_refused(result, code, names, tmp_path, expected)
    assert path.read_bytes() == before


def test_uncovered_provenance_text_does_not_block_reading_or_resuming(tmp_path, interrupted):
    # wall_time_s is provenance, outside the checksums (it differs from run to run); a string there is
    # read as it is and a resumed run restarts its clock
    path = tmp_path / "r.h5"
    path.write_bytes(interrupted.read_bytes())
    with h5py.File(path, "r+") as f:
        f.attrs["wall_time_s"] = "abc"
    assert cli("verify", path).exit_code == 0
    (tmp_path / "tiny.toml").write_text(TINY)
    r = cli("run", tmp_path / "tiny.toml", "-o", path, "-q", "--resume")
    assert r.exit_code == 0, r.output
    assert grainstress.open(path).completed == 96
    assert {p.name for p in tmp_path.iterdir()} == {"r.h5", "r.png", "tiny.toml"}
