"""Observables of the tensorial models: correlation (eq. ``C2vect``, fig. ``Cvectfig``), histograms, I/O.

* Random overload, no disorder, on the lattice cone (three-leg p = 0):
  F_t(x,t) = ½[w0(x - t) + w0(x + t)], so C(x,t) is two δ peaks, A0²/2 at
  x = 0 and A0²/4 at x = 2c0t ("of half the amplitude", footnote of section
  ``tensorial``); tested on ⟨a(x)⟩ with statistical pulls (< 4.5).
* With disorder (p uniform in [0, 1/2]) the second peak survives near
  2·c0·t, c0 = √(1 - ⟨p⟩)·tanψ (measured at 14 columns for 2c0t = 13.9).
* Uniform overload without disorder: every site is equal, C ≡ 0 exactly.
* σzz histogram: u = σzz/⟨σzz⟩_d has mean 1 exactly (periodic sides, uniform
  overload: ΣF_t = W·(d·w_g + B0) on every row); the σxz
  histogram of per-realisation fractions sums to 1 in every realisation.
* Results are batch-size invariant bit for bit, survive the HDF5 round trip
  and resume to the same bits.
"""
import numpy as np
import pytest
import xarray as xr

import grainstress

from tests.conftest import run_interrupted
from tests.helpers.tensorial import tscene

A0 = 1.0
RANDOM_TOP = {"grain_weight": 0.0, "overload": {"kind": "random", "A0": A0, "mean": 0.0}}


def corr(model, load, realisations=2000, depths=(9, 13)):
    s = tscene(model, silo={"width": 64, "height": max(depths)}, load=load,
               observe={"depths": list(depths), "correlation": {"max_lag": 31}, "profile": False},
               ensemble={"realisations": realisations, "seed": 4})
    return grainstress.run(s).dataset


def test_random_overload_correlation_is_two_delta_peaks_without_disorder():
    ds = corr({"kind": "three_leg", "p": 0.0}, RANDOM_TOP)
    for d in (9, 13):
        t = d - 1
        expect = np.zeros(32)
        expect[0], expect[2 * t] = A0 ** 2 / 2, A0 ** 2 / 4
        a, sem = ds.corr_mean.sel(corr_depth=d).values, ds.corr_sem.sel(corr_depth=d).values
        pulls = (a - expect) / sem
        assert np.abs(pulls).max() < 4.5, pulls


def test_random_overload_correlation_keeps_its_second_peak_near_2_c0_t_with_disorder():
    ds = corr({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.5}}, RANDOM_TOP, realisations=500,
              depths=(9,))
    C = ds.correlation.sel(corr_depth=9).values
    second = 4 + int(np.argmax(C[4:]))
    assert abs(second - 2 * np.sqrt(0.75) * 8) <= 2, C
    assert C[second] > 10 * float(ds.corr_sem.sel(corr_depth=9).max())


def test_uniform_overload_correlation_vanishes_without_disorder_not_with():
    load = {"grain_weight": 1.0, "overload": {"kind": "uniform", "B0": 5.0}}
    assert (corr({"kind": "three_leg", "p": 0.3}, load, realisations=3).correlation.values == 0).all()
    ds = corr({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}}, load, realisations=64)
    C = ds.correlation.values
    assert np.isfinite(C).all() and (C[:, 0] > 0).all()


FULL = dict(silo={"width": 24, "height": 16}, ensemble={"realisations": 70, "seed": 3, "batch": 32},
            load={"grain_weight": 1.0, "overload": {"kind": "random", "A0": 0.5, "mean": 1.0}},
            observe={"depths": [4, 16], "histogram": {"bins": 12, "u_max": 3.0},
                     "response": {"depths": [6, 16], "samples": 2}, "correlation": {"max_lag": 5}})
MODELS = [{"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}},
          {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.1, "sigma2": 0.15, "distribution": "gaussian",
           "corr_rows": 2}]


@pytest.mark.parametrize("model", MODELS, ids=["three-leg", "double-scalar"])
def test_histograms_are_normalised(model):
    load = {"grain_weight": 1.0, "overload": {"kind": "uniform", "B0": 1.0}}
    ds = grainstress.run(tscene(model, **{**FULL, "load": load})).dataset
    np.testing.assert_allclose(ds.hist_u_mean.values, 1.0, rtol=1e-12)      # ⟨σzz⟩_d is the nominal mean
    np.testing.assert_allclose(ds.hist_sxz_u_mean.values, 0.0, atol=1e-12)  # ΣF_x = 0 on every row
    np.testing.assert_allclose(ds.hist_sxz_mean.sum("sxz_bin_ext").values, 1.0, rtol=1e-12)
    total = ds.hist_counts.sum("w_bin") + ds.hist_under + ds.hist_over
    assert (total.values == 24 * 70).all()
    np.testing.assert_array_equal(ds.hist_negative_fraction.values, ds.hist_under.values / total.values)


@pytest.mark.parametrize("model", MODELS, ids=["three-leg", "double-scalar"])
def test_batch_size_invariance_bit_for_bit(model):
    ref = grainstress.run(tscene(model, **FULL)).dataset
    for batch in (64, 96):
        other = grainstress.run(tscene(model, **FULL), **{"ensemble.batch": batch}).dataset
        for name in ref.data_vars:
            np.testing.assert_array_equal(other[name].values, ref[name].values, err_msg=f"{name} batch {batch}")


def test_hdf5_round_trip_and_resume(tmp_path):
    s = tscene(MODELS[1], **FULL)
    res = grainstress.run(s, tmp_path / "r.h5")
    ref = res.dataset
    ds = xr.open_dataset(tmp_path / "r.h5", engine="h5netcdf")
    for name in ref.data_vars:
        np.testing.assert_array_equal(ds[name].values, ref[name].values, err_msg=name)
    back = grainstress.open(tmp_path / "r.h5")
    assert back.scene == s and back.plan == res.plan
    xr.testing.assert_identical(back.dataset.drop_attrs(), ref.drop_attrs())
    run_interrupted(s, tmp_path / "part.h5", batches=2)
    resumed = grainstress.run(s, tmp_path / "part.h5", resume=True).dataset
    for name in ref.data_vars:
        np.testing.assert_array_equal(resumed[name].values, ref[name].values, err_msg=name)


def test_response_channel_shares_the_disorder_of_the_loaded_channel():
    # weightless grains and a unit point force at the source: the loaded channel *is* the response
    s = tscene({"kind": "de_gennes", "eta": {"kind": "random", "mean": 0.4, "sigma": 0.3},
                "mu": {"kind": "random", "mean": 0.0, "scale": 0.2, "sigma": 0.5}},
               silo={"width": 32, "height": 20}, ensemble={"realisations": 5},
               load={"grain_weight": 0.0, "overload": {"kind": "point", "column": 16, "magnitude": 1.0}},
               observe={"response": {"depths": [20]}, "fields": True})
    res = grainstress.run(s)
    for r, f in res.fields.items():
        np.testing.assert_array_equal(f[0], f[1])
    assert res.dataset.response_var.values.max() > 0           # and the realisations differ
