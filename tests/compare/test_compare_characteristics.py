"""``compare`` on the characteristics network (grainstress/models/characteristics/compare.py).

* Δ = 0: the response is two δ peaks at x = ±c0·t and R_s = ±c0/2 (eq. G0vectreal), exactly
  (zero error bars: the rounding allowance of grainstress/comparison.py only); the generations lie
  at t = n·a/(2c0).  Read with c0 = 0.7 instead of 0.6 the depths fail (7/6 off).
* Δ = 0.2 (figure green): the averaged response is even and R_s odd (the network's mirror symmetry);
  the antisymmetric part is zero within √(sem(x)² + sem(-x)²), Bonferroni at α = 1e-3; a response
  shifted by one column (tampered) fails.
"""
import dataclasses

import numpy as np

from grainstress.observables.moments import Moments

from .helpers import assert_all_pass, run, verdicts, with_plan


def test_no_disorder_delta_peaks_and_generation_depths():
    res = run({"silo": {"width": 64, "height": 61}, "model": {"kind": "characteristics", "c0": 0.6, "delta": 0.0},
               "ensemble": {"realisations": 3}, "observe": {"response": {"depths": [1, 12, 61], "source": 30}},
               "run": {"backend": "numpy"}})
    assert_all_pass(res, {"profile <w>(d)", "response R(x, d=12)", "response R_s(x, d=61)", "generation depth t(n)"})
    v = verdicts(with_plan(res, c0=0.7))
    assert v["generation depth t(n)"] is False and v["response R_s(x, d=61)"] is False


def test_disordered_network_response_is_mirror_symmetric_and_a_shifted_one_is_not():
    res = run({"silo": {"width": 100, "height": 52}, "model": {"kind": "characteristics", "c0": 1.0, "delta": 0.2},
               "ensemble": {"realisations": 512, "seed": 1},
               "observe": {"response": {"depths": [52], "source": 50, "samples": 0}}, "run": {"backend": "numpy"}})
    assert_all_pass(res, {"profile <w>(d)", "R(x) - R(-x), d=52", "R_s(x) + R_s(-x), d=52"})
    m = res.state["response"]
    shifted = Moments(m.n, np.roll(m.mean, 1, axis=-1), np.roll(m.m2, 1, axis=-1))
    assert verdicts(dataclasses.replace(res, state={**res.state, "response": shifted}))["R(x) - R(-x), d=52"] is False
