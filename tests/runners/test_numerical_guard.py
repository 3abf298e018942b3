"""Runs that rounding or overflow would ruin stop with a clear reason, and keep what was completed.

The characteristics network without restarts broadens without bound
(section 5.2: the histogram "keeps broadening and never reaches a stationary
shape"); measured here (NumPy, width 64, float64), the standard deviation of
F_t over its mean at depth 2000 is 1.2e3 for Δ = 0.1, 1.1e17 for Δ = 0.2 and
5.8e125 for Δ = 0.5, and in float32 Δ -> 1 overflows to NaN within 200
generations.  The guard (grainstress/runners/guard.py) stops a run as soon as
std/mean exceeds eps^-1/2 (6.7e7 in float64) or a moment is not finite, names
the depth and the remedy (model.restart_depth), and writes nothing of the
failing batch.
"""
import numpy as np
import pytest

import grainstress

from grainstress.runners.guard import NumericalError


def chars(delta, height, precision="float64", restart=None, realisations=32, batch=32):
    model = {"kind": "characteristics", "c0": 1.0, "delta": delta}
    if restart:
        model["restart_depth"] = restart
    return grainstress.Scene.from_dict({
        "silo": {"width": 64, "height": height}, "model": model,
        "ensemble": {"realisations": realisations, "seed": 1, "batch": batch},
        "observe": {"depths": [height], "histogram": {"bins": 20, "u_max": 6.0}, "profile": True},
        "run": {"backend": "numpy", "precision": precision}})


def test_broadening_beyond_what_float64_resolves_is_refused_with_the_remedy():
    with pytest.raises(NumericalError) as info:
        grainstress.run(chars(0.5, 400))
    msg = str(info.value)
    assert "fluctuates" in msg and "eps^-1/2" in msg and "model.restart_depth" in msg, msg


def test_overflow_to_nan_in_float32_is_refused():
    with pytest.raises(NumericalError) as info:
        grainstress.run(chars(0.999999, 200, precision="float32"))
    assert "non-finite" in str(info.value) or "fluctuates" in str(info.value)


def test_moderate_runs_pass_the_guard():
    # Δ = 0.1 at 400 generations: std/mean = O(1); restarts (t_D = 10a) keep Δ = 0.2 resolved at 1000
    for sc in (chars(0.1, 400), chars(0.2, 1000, restart=10.0)):
        ds = grainstress.run(sc).dataset
        assert np.isfinite(ds.profile_mean.values).all()


def test_the_failing_batch_is_not_written(tmp_path):
    # Δ = 0.2 without restarts: std/mean crosses 6.7e7 between depths 200 and 2000
    out = tmp_path / "run.h5"
    sc = chars(0.2, 2000, realisations=64, batch=32)
    with pytest.raises(NumericalError):
        grainstress.run(sc, out)
    assert not out.exists() or grainstress.open(out).completed == 0
