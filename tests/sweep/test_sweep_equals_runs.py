"""A sweep holds, at every grid point, the same bits as a run of that point's scene alone."""
import itertools

import numpy as np
import xarray as xr

import grainstress
from grainstress.runners.sweep import open_sweep

from tests.sweep._helpers import VARY, assert_bits_equal, scene


def test_swept_dataset_equals_the_individual_runs_bit_for_bit(tmp_path):
    sc = scene()
    out = tmp_path / "sweep.h5"
    ds = grainstress.sweep(sc, VARY, out)
    assert list(ds.dims)[:2] == ["model.p.p_max", "load.grain_weight"]
    assert ds["model.p.p_max"].values.tolist() == [0.5, 1.0]
    assert bool(ds.point_done.all()) and ds.attrs["points_completed"] == 4
    on_disk = open_sweep(out)
    plain = xr.open_dataset(out, engine="h5netcdf")       # any netCDF reader: no grainstress needed
    assert plain["profile_mean"].dims == ds["profile_mean"].dims
    plain.close()
    assert not out.with_name(out.name + ".parts").exists()
    for p_max, w in itertools.product([0.5, 1.0], [1.0, 2.0]):
        alone = grainstress.run(sc, **{"model.p.p_max": p_max, "load.grain_weight": w}).dataset
        where = {"model.p.p_max": p_max, "load.grain_weight": w}
        for got in (ds, on_disk):
            point = got.sel(where)
            assert_bits_equal(point, alone, names=list(alone.data_vars) + list(alone.coords))
            assert point.scene_toml.item() == sc.replace(**where).to_toml()


def test_in_memory_sweep_equals_the_file_sweep(tmp_path):
    sc = scene()
    mem = grainstress.sweep(sc, {"model.p.p_max": [0.5, 1.0]})
    disk = grainstress.sweep(sc, {"model.p.p_max": [0.5, 1.0]}, tmp_path / "s.h5")
    assert_bits_equal(mem, disk, names=[v for v in disk.variables if not v.startswith("point_")])


def test_swept_height_aligns_depth_by_outer_join():
    sc = scene()
    ds = grainstress.sweep(sc, {"silo.height": [8, 10]}, **{"observe.depths": [4, 8]})
    assert ds.sizes["depth"] == 10
    short = ds.profile_mean.sel({"silo.height": 8})
    # the 8-row silo has no rows 9 and 10: NaN there, its own numbers above
    assert np.isnan(short.sel(depth=[9, 10])).all()
    alone = grainstress.run(sc, **{"silo.height": 8}).dataset
    assert short.sel(depth=slice(1, 8)).values.tobytes() == alone.profile_mean.values.tobytes()

