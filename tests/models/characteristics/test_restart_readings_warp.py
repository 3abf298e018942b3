"""The Warp kernels of the restart readings (``model.restart``, ``restart_shear``, ``restart_at``) reproduce
the NumPy reference, observable by observable.

The scene of ``test_warp_matches_numpy.py`` (24 columns, Δ = 0.5 in float64 with a random overload, the
response channel, histograms, a batch that does not divide the ensemble; restarts every 8 generations),
under four readings in float64 that between them take every rule, both F_x treatments and both restart
timings, and one in float32.  Each compiles one Warp module.

Tolerances, as there (their derivation in that file's docstring): float64 rtol = 1e-12 with the counts
exact (the re-deposit is the reference's arithmetic in the reference's order; the nearest-neighbour
search compares the same rounded positions; the depth test sums the η in the same sequential order in
float64, so every realisation restarts at the same generation on both); float32 rtol = 4·H·ε32 with at
most 2 counts apart.
"""
import numpy as np
import pytest

import grainstress

from tests.models.characteristics.test_warp_matches_numpy import EPS32, compare, devices, scene

pytest.importorskip("warp")

READINGS_F64 = [("cic", "reset", "generations"), ("cic_staggered", "average", "depth"),
                ("nearest", "reset", "depth"), ("nearest_conservative", "average", "generations")]


def with_reading(s, rule, shear, at):
    return s.replace(**{"model.restart": rule, "model.restart_shear": shear, "model.restart_at": at})


@pytest.mark.parametrize("device", devices())
@pytest.mark.parametrize("reading", READINGS_F64, ids=["/".join(r) for r in READINGS_F64])
def test_warp_float64_restart_reading_matches_numpy(device, reading):
    s = with_reading(scene("float64", 0.5, 41, {"kind": "random", "A0": 0.5, "mean": 1.0}), *reading)
    ref = grainstress.run(s).dataset
    got = grainstress.run(s, **{"run.backend": "warp", "run.device": device}).dataset
    compare(ref, got, 1e-12, 0)
    assert float(ref.profile_mean.values[-1]) > 0.0


@pytest.mark.parametrize("device", devices())
def test_warp_float32_staggered_reset_by_depth_matches_numpy_and_batch_size(device):
    H = 40
    s = with_reading(scene("float32", 0.3, H, {"kind": "none"}), "cic_staggered", "reset", "depth")
    ref = grainstress.run(s).dataset
    got = grainstress.run(s, **{"run.backend": "warp", "run.device": device}).dataset
    compare(ref, got, 4 * H * EPS32, 2)
    other = grainstress.run(s, **{"run.backend": "warp", "run.device": device, "ensemble.batch": 64}).dataset
    for name in got.data_vars:                      # whole granules: the batch size changes no bit
        np.testing.assert_array_equal(got[name].values, other[name].values, err_msg=name)
