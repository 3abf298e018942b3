"""A characteristics run goes through the whole pipeline: registry, runner, HDF5 file, xarray view."""
import numpy as np
import pytest

import grainstress
from grainstress.models.registry import resolve

from tests.helpers.characteristics import cscene


def test_results_round_trip_through_hdf5(tmp_path):
    s = cscene(0.3, 1.0, 5.0, silo={"width": 32, "height": 30}, ensemble={"realisations": 40},
               observe={"depths": [30], "histogram": {"bins": 20, "u_max": 4.0},
                        "response": {"depths": [15, 30], "samples": 2}})
    res = grainstress.run(s, out=tmp_path / "c.h5")
    back = grainstress.open(tmp_path / "c.h5").dataset
    ds = res.dataset
    for name in ("gen_depth_mean", "arch_fraction_mean", "arch_total", "hist_positive_density",
                 "hist_negative_fraction", "profile_shear_var", "response_shear_mean", "response_samples"):
        np.testing.assert_array_equal(back[name].values, ds[name].values, err_msg=name)
    assert any("characteristics network" in e for e in res.provenance["effects"])


def test_backend_resolution():
    assert resolve(cscene(0.1)) == ("numpy", "cpu")
    with pytest.raises(ValueError, match="has no kernel for model.kind = 'characteristics'"):
        resolve(cscene(0.1, run={"backend": "taichi", "device": "cpu"}))
    with pytest.raises(ValueError, match="numpy backend runs on the CPU only"):
        resolve(cscene(0.1, run={"backend": "numpy", "device": "cuda"}))
