"""Warp and Taichi (CPU) against the NumPy reference, for the 2+1-D tensorial model.

The compiled kernels do the reference's arithmetic operation by operation (FMA contraction off,
the same gather order, the same Philox keying of :mod:`grainstress.formulae.uniform`), so the state
is the same bits: the unaveraged responses agree exactly and the histogram counts too.  The
statistics are float64 sums taken in another order (per line, then per realisation, then merged
per granule), so they agree to rounding: |a - b| <= 1e-12·|a| plus a floor of 1e-12 times the
variable's scale (s for means and error bars, s² for variances, n·s² for M2, s the largest vertical
force), for the quantities that are zero to rounding (the mean of F_x, F_y).

Two scenes cover both stars, both leg rules, both draws per grain, both sides and precisions,
a layer width that is not a multiple of K (the last Philox block of a line is partial), every
observable (profile, histogram, response with its radial averages and samples, correlation), and a
batch of two granules, the second partial.
"""
import os

import numpy as np
import pytest

import grainstress
from grainstress.testing.equivalence import compare_datasets

SCENES = {
    "square-periodic-float64": {
        "silo": {"width": 12, "height": 9},
        "model": {"kind": "three_leg_3d", "lattice": "square", "tan_psi": 1.2, "p": {"kind": "uniform", "p_max": 0.6}},
        "load": {"grain_weight": 1.0, "overload": {"kind": "random", "A0": 0.5}},
        "observe": {"depths": [3, 9], "histogram": {"bins": 8, "u_max": 3.0}, "correlation": {"max_lag": 4},
                    "response": {"depths": [2, 9], "source": 3, "source_y": 8, "samples": 2}},
        "run": {"precision": "float64"}},
    "triangular-open-float32": {
        "silo": {"width": 10, "height": 7, "boundary": "open"},
        "model": {"kind": "random_symmetric_3d", "lattice": "triangular", "c0": 0.5, "sigma": 0.2, "tan_psi": 0.9,
                  "spread_t": 0.8, "spread_h": 0.9},
        "load": {"grain_weight": 1.0, "overload": {"kind": "uniform", "B0": 2.0}},
        "observe": {"depths": [4, 7], "histogram": {"bins": 8, "u_max": 3.0}, "correlation": {"max_lag": 3},
                    "response": {"depths": [7], "samples": 1}},
        "run": {"precision": "float32"}},
}


# Warp's device (cpu here; cuda on the GPU machine, where Warp's CUDA code is compiled without FMA contraction
# as on the CPU, so the same exact standard holds); Taichi stays on the CPU (its CUDA cases: test_3d_taichi_cuda)
WARP_DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")


def run(name, backend):
    d = {**SCENES[name], "ensemble": {"realisations": 40, "seed": 7, "batch": 64}}
    d["run"] = {**d["run"], "backend": backend, "device": WARP_DEVICE if backend == "warp" else "cpu"}
    return grainstress.run(grainstress.Scene.from_dict(d)).dataset


@pytest.fixture(scope="module")
def reference():
    return {name: run(name, "numpy") for name in SCENES}


def floors(ds, rtol: float = 1e-12) -> dict:
    s = float(np.abs(ds.profile_mean.values).max()) + 3.0
    out = {}
    for v in ds.data_vars:
        if v.endswith("_m2"):
            n = float(np.max(ds[v.replace("_m2", "_n")].values))
            out[v] = rtol * n * s * s
        elif v.endswith("_var"):
            out[v] = rtol * s * s
        else:
            out[v] = rtol * s
    return out


@pytest.mark.parametrize("backend", ["warp", "taichi"])
@pytest.mark.parametrize("name", list(SCENES))
def test_compiled_backend_matches_numpy(reference, name, backend):
    ref, out = reference[name], run(name, backend)
    np.testing.assert_array_equal(out.response_samples.values, ref.response_samples.values)
    for v in ("hist_counts", "hist_under", "hist_over"):
        np.testing.assert_array_equal(out[v].values, ref[v].values)
    problems = compare_datasets(ref, out, rtol=1e-12, atol=0.0, atol_by_var=floors(ref))
    assert not problems, problems
    # on a periodic layer the mean vertical force grows by w_g = 1 per row exactly (conservation: the top
    # row's overload, of sample mean not quite 0, is carried down), and the shear's mean stays 0
    if name.startswith("square"):
        prof = out.profile_mean.values
        np.testing.assert_allclose(prof - prof[0], np.arange(prof.size), rtol=0, atol=1e-13 * prof.size)
        assert np.abs(out.profile_shear_xy_mean.values).max() < 1e-13 * prof.size
