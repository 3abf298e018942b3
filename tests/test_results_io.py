"""Results files: xarray round trip, provenance, resume, refusal to overwrite, bad files."""
import h5py
import numpy as np
import pytest
import xarray as xr

import grainstress
from grainstress.io import ResultsFileError

from tests.conftest import run_interrupted

FULL = dict(silo={"width": 24, "height": 12}, ensemble={"realisations": 70, "seed": 3, "batch": 32},
            observe={"depths": [4, 12], "histogram": {"bins": 12, "u_max": 4.0},
                     "response": {"depths": [6, 12], "samples": 2}, "correlation": {"max_lag": 5}})


def test_hdf5_round_trip_through_xarray(scene_factory, tmp_path):
    s = scene_factory(**FULL)
    res = grainstress.run(s, tmp_path / "r.h5")
    ds = xr.open_dataset(tmp_path / "r.h5", engine="h5netcdf")
    ref = res.dataset
    for name in ref.data_vars:
        np.testing.assert_array_equal(ds[name].values, ref[name].values, err_msg=name)
        assert ds[name].dims == ref[name].dims
    for dim in ("depth", "x", "hist_depth", "w_bin", "response_depth", "lag", "corr_depth", "sample"):
        np.testing.assert_array_equal(ds[dim].values, ref[dim].values)
    assert ds.attrs["realisations_completed"] == 70
    back = grainstress.open(tmp_path / "r.h5")
    assert back.scene == s and back.completed == 70
    xr.testing.assert_identical(back.dataset.drop_attrs(), ref.drop_attrs())


def test_provenance_recorded(scene_factory, tmp_path):
    grainstress.run(scene_factory(**FULL), tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5") as f:
        a = dict(f.attrs)
        toml = f["scene_toml"][()].decode()
    for key in ("grainstress_version", "git_revision", "backend", "backend_version", "device", "precision",
                "seed", "realisations_completed", "wall_time_s", "effects"):
        assert key in a, key
    assert a["backend"] == "numpy" and a["seed"] == 3 and a["precision"] == "float64"
    assert grainstress.Scene.from_toml_text(toml) == scene_factory(**FULL)
    assert "profile" in a["effects"] and "response channel" in a["effects"]


def test_batch_size_invariance_bit_for_bit(scene_factory):
    # 70 realisations in batches of 32, 64 and one of 96: granules of 32 make the merge order fixed
    ref = grainstress.run(scene_factory(**FULL)).dataset
    for batch in (64, 96, 40):            # 40 is rounded down to one granule, 32
        other = grainstress.run(scene_factory(**FULL), **{"ensemble.batch": batch}).dataset
        for name in ref.data_vars:
            np.testing.assert_array_equal(other[name].values, ref[name].values, err_msg=f"{name} batch {batch}")


def test_resume_continues_to_the_same_bits(scene_factory, tmp_path):
    s = scene_factory(**FULL)
    full = grainstress.run(s, tmp_path / "full.h5").dataset
    run_interrupted(s, tmp_path / "part.h5", batches=2)
    assert grainstress.open(tmp_path / "part.h5").completed == 64   # two batches of 32 kept
    resumed = grainstress.run(s, tmp_path / "part.h5", resume=True).dataset
    for name in full.data_vars:
        np.testing.assert_array_equal(resumed[name].values, full[name].values, err_msg=name)


def test_existing_file_is_not_overwritten(scene_factory, tmp_path):
    s = scene_factory(**FULL)
    grainstress.run(s, tmp_path / "r.h5")
    with pytest.raises(FileExistsError, match="--resume.*--overwrite"):
        grainstress.run(s, tmp_path / "r.h5")
    grainstress.run(s, tmp_path / "r.h5", overwrite=True)


def test_resume_refuses_another_scene(scene_factory, tmp_path):
    grainstress.run(scene_factory(**FULL), tmp_path / "r.h5")
    other = scene_factory(**{**FULL, "silo": {"width": 26, "height": 12}})
    with pytest.raises(ResultsFileError, match="another scene"):
        grainstress.run(other, tmp_path / "r.h5", resume=True)


def test_corrupt_and_foreign_files_get_clear_errors(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not an hdf5 file at all")
    with pytest.raises(ResultsFileError, match="not a readable HDF5 file"):
        grainstress.open(bad)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = 1
    with pytest.raises(ResultsFileError, match="not a grainstress results file"):
        grainstress.open(foreign)
    with pytest.raises(ResultsFileError, match="no results file"):
        grainstress.open(tmp_path / "missing.h5")


def test_truncated_file_gets_a_clear_error(scene_factory, tmp_path):
    grainstress.run(scene_factory(**FULL), tmp_path / "r.h5")
    data = (tmp_path / "r.h5").read_bytes()
    (tmp_path / "t.h5").write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsFileError):
        grainstress.open(tmp_path / "t.h5")


def test_other_layout_version_is_refused(scene_factory, tmp_path):
    grainstress.run(scene_factory(**FULL), tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5", "a") as f:
        f.attrs["layout_version"] = 999
    with pytest.raises(ResultsFileError, match="layout version 999"):
        grainstress.open(tmp_path / "r.h5")


def test_unwritable_path_gives_clear_error(scene_factory, tmp_path):
    with pytest.raises(ResultsFileError, match="does not exist"):
        grainstress.run(scene_factory(**FULL), tmp_path / "no" / "such" / "dir" / "r.h5")


def test_a_scene_that_observes_nothing_still_runs(scene_factory, tmp_path):
    s = scene_factory(ensemble={"realisations": 70}, observe={"profile": False})
    res = grainstress.run(s, tmp_path / "r.h5")
    assert res.completed == 70 and res.state == {}
    assert grainstress.open(tmp_path / "r.h5").completed == 70
