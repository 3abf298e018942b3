"""The Warp kernel of the characteristics network reproduces the NumPy reference, observable by observable.

One small scene per precision (each compiles one Warp module, a few seconds
on CPU), with disorder, restarts, a random top overload (float64), the
response channel, histograms and a batch that does not divide the ensemble.
Runs on every Warp device present ("cpu" always, "cuda" when there is one).

Tolerances, element-wise |warp - numpy| <= rtol·(|numpy| + S), S the
variable's natural scale (its largest |value|, or for a mean the largest
standard deviation of the same quantity, so that means that cancel, like
<F_x> = 0, are compared on the scale of their fluctuations):

* float64: the state is the same IEEE arithmetic in the same order (FMA
  contraction off, same summation order in a child and in the restart's
  gather); the statistics differ only in the order of their float64 sums
  (per-realisation sums merged by Chan's formula against one two-pass sum
  per granule): rtol = 1e-12.  Measured: identical bits on CPU.
* float32: NumPy's float32 ``tan`` and the C library's ``tanf`` may differ
  by an ulp, so a speed c differs by δ <= ε32; the forces are linear in the
  legs, which change by <= δ·(|F_t| + |F_x|/c), and the change is carried
  (not amplified on average) from generation to generation, so the relative
  difference grows at most linearly: rtol = 4·H·ε32 (H generations).
  Measured 6·ε32 at H = 40, Δ = 0.3, a 25-fold margin.  Counts (histogram,
  arching) may then differ only for a value within that distance of a bin
  edge or of the arching threshold: none occurred; at most 2 are allowed.
"""
import os
import numpy as np
import pytest

wp = pytest.importorskip("warp")

import grainstress  # noqa: E402

EPS32 = 2.0 ** -23
COUNTS = ("hist_counts", "hist_under", "hist_over", "arch_total")


def devices():
    wp.init()
    only = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE")   # the GPU session sets "cuda"
    if only:
        return [only]
    return ["cpu"] + (["cuda"] if wp.is_cuda_available() else [])


def scene(precision, delta, height, overload):
    return grainstress.Scene.from_dict({
        "silo": {"width": 24, "height": height},
        "model": {"kind": "characteristics", "c0": 0.8, "delta": delta, "restart_depth": 5.0},
        "load": {"overload": overload},
        "ensemble": {"realisations": 40, "seed": 3, "batch": 32},
        "observe": {"depths": [1, height // 2, height], "histogram": {"bins": 12, "u_max": 4.0},
                    "response": {"depths": [1, 2, height // 2, height], "source": 7, "samples": 2}},
        "run": {"backend": "numpy", "precision": precision}})


def scale(ds, name):
    v = np.abs(np.asarray(ds[name].values, np.float64))
    s = np.nanmax(v) if v.size else 0.0
    if name.endswith("_mean") and name[:-5] + "_var" in ds:
        s = max(s, float(np.sqrt(np.nanmax(ds[name[:-5] + "_var"].values))))
    return s


def compare(ref, got, rtol, count_slack):
    problems = []
    assert sorted(ref.data_vars) == sorted(got.data_vars)
    for name in ref.data_vars:
        a = np.asarray(ref[name].values, np.float64)
        b = np.asarray(got[name].values, np.float64)
        if name in COUNTS:
            if np.abs(a - b).sum() > count_slack:
                problems.append(f"{name}: counts differ by {np.abs(a - b).sum():g}")
            continue
        bad = ~(np.abs(a - b) <= rtol * (np.abs(a) + scale(ref, name))) & ~(np.isnan(a) & np.isnan(b))
        if bad.any():
            i = np.unravel_index(int(np.argmax(np.where(bad, np.abs(a - b), -1))), a.shape)
            problems.append(f"{name}: {a[i]!r} vs {b[i]!r} at {i}")
    assert not problems, "warp differs from numpy:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("device", devices())
def test_warp_float64_matches_numpy_and_batch_size(device):
    s = scene("float64", 0.5, 41, {"kind": "random", "A0": 0.5, "mean": 1.0})
    ref = grainstress.run(s).dataset
    got = grainstress.run(s, **{"run.backend": "warp", "run.device": device}).dataset
    compare(ref, got, 1e-12, 0)
    other = grainstress.run(s, **{"run.backend": "warp", "run.device": device, "ensemble.batch": 64}).dataset
    for name in got.data_vars:                      # whole granules: the batch size changes no bit
        np.testing.assert_array_equal(got[name].values, other[name].values, err_msg=name)


@pytest.mark.parametrize("device", devices())
def test_warp_float32_matches_numpy_to_rounding_bound(device):
    H = 40
    s = scene("float32", 0.3, H, {"kind": "none"})
    ref = grainstress.run(s).dataset
    got = grainstress.run(s, **{"run.backend": "warp", "run.device": device}).dataset
    compare(ref, got, 4 * H * EPS32, 2)
