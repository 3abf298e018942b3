"""Section 2.4 (figure ``repscalar``): the centroid [x](t) of the response wanders, <[x]> = 0 and <[x]²> ∝ t^(1/2).

On the lattice the result is exact (:mod:`grainstress.theory.lattice_walks`:
two walkers in one environment, sticky at contact), so the simulation is
compared point by point within its error bars; the t^(1/2) law is the
exact curve's large-t slope.
"""
import numpy as np
import pytest

import grainstress
from grainstress.theory.lattice_walks import centroid_variance, qq_moments


@pytest.mark.parametrize("legs,family", [(2, "uniform"), (3, "uniform"), (2, "binary")])
def test_centroid_wandering_matches_exact_lattice_result(legs, family, full):
    H = 256
    R = 16384 if full else 1024
    s = grainstress.Scene.from_dict({
        "silo": {"width": 128, "height": H}, "model": {"legs": legs, "q": {"family": family}},
        "ensemble": {"realisations": R, "seed": 2},
        "observe": {"profile": False, "response": {"samples": 0}}, "run": {"backend": "auto"}})
    ds = grainstress.run(s).dataset
    exact = centroid_variance(legs, qq_moments(family, legs), H)
    c2, sem = ds.centroid2_mean.values, ds.centroid2_sem.values
    sure = sem == 0          # e.g. binary q at depth 2: every realisation has [x]² = 1/4 exactly
    np.testing.assert_allclose(c2[sure], exact[sure], rtol=1e-12)
    pulls = (c2 - exact)[~sure] / sem[~sure]
    # errors at neighbouring depths are strongly correlated (one walk), so the max over 255
    # depths behaves like a few independent draws: |pull| < 4 fails by chance with p < 1e-3
    assert np.abs(pulls).max() < 4.0
    cm, cs = ds.centroid_mean.values[~sure], ds.centroid_sem.values[~sure]
    assert np.abs(cm / cs).max() < 4.5                                  # <[x]> = 0


def test_centroid_wandering_is_subdiffusive_t_to_the_half():
    # the exact lattice curve's local exponent tends to 1/2 (the local time of the difference walk)
    t = np.arange(1, 1 << 14)
    e = centroid_variance(2, qq_moments("uniform", 2), len(t) + 1)[1:]
    slope = np.polyfit(np.log(t[4096:]), np.log(e[4096:]), 1)[0]
    assert abs(slope - 0.5) < 0.01
