"""A batch of one realisation on the NumPy reference backend, with every overload kind: the top row must be a
fresh writable array (a (1, W) broadcast view is already contiguous, so ``np.ascontiguousarray`` returned the
read-only view and adding the overload in place failed).  Exact invariant: with periodic sides and no grain
weight, every row carries the top row's total load plus the weight above it, to rounding (1e-12 relative):
the nominal mean, or (random overload) the nominal mean shifted by the same amount at every depth."""
from __future__ import annotations

import numpy as np
import pytest

import grainstress
from grainstress.scene import builtin_scene

OVERLOADS = [{"kind": "uniform", "B0": 1.5}, {"kind": "point", "column": 3, "magnitude": 2.0},
             {"kind": "random", "mean": 1.0, "A0": 0.5}]
SCENES = {"default": {"silo.width": 64, "silo.height": 8, "observe.depths": [8], "observe.response.depths": [8]},
          "three-leg-pM1": {"silo.width": 32, "silo.height": 8, "observe.depths": [8]},
          "characteristics": {"silo.width": 32, "silo.height": 8, "observe.depths": [8]}}


@pytest.mark.parametrize("overload", OVERLOADS, ids=[o["kind"] for o in OVERLOADS])
@pytest.mark.parametrize("name", list(SCENES))
def test_one_realisation_runs_with_every_overload(name, overload):
    s = builtin_scene(name).replace(**{**SCENES[name], "ensemble.realisations": 1, "run.backend": "numpy",
                                       "load.overload": overload, "observe.profile": True})
    res = grainstress.run(s)
    assert res.completed == 1
    prof = res.dataset.profile_mean.values
    assert np.isfinite(prof).all()
    if name == "characteristics":           # the network's generations are not rows of fixed width
        return
    if overload["kind"] == "random":        # this realisation's top total differs from the nominal one,
        excess = prof - res.plan.nominal_means    # by the same amount at every depth
        assert np.ptp(excess) <= 1e-12 * np.abs(prof).max(), excess
    else:
        np.testing.assert_allclose(prof, res.plan.nominal_means, rtol=1e-12)
