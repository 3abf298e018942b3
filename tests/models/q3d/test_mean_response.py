"""The averaged point response and the centroid wandering on 2+1-D lattices, against exact lattice results.

* <G(x, y, t)> is exactly the fixed-q propagation of the unit source (eq. ``Q2`` on the lattice,
  :func:`grainstress.theory.layers.mean_response`): without disorder (``fixed`` q) the simulated
  response *is* it, to rounding (1e-13: a few float64 roundings per row on values <= 1); with
  uniform q it is its mean, within z standard errors of the mean over realisations.
* <[x]² + [y]²>(t) of the response's centroid is the pair-walk result
  (:func:`grainstress.theory.layers.centroid_wandering`), exact on the lattice; it grows as ln t.

z: the two-sided Bonferroni quantile at family-wise level 1e-3 over the points compared (a
correct theory fails by chance with probability <= 1e-3); the error bars are the spread between
independent realisations (256 of them: normal quantiles apply).  The silos are periodic and the
response stays far from wrapping (its spread after 16 rows is ~2 spacings in a layer of 16).
"""
import numpy as np
import pytest
from scipy import stats

import grainstress
from grainstress.theory.lattice_walks import qq_moments
from grainstress.theory.layers import centroid_wandering, mean_response
from tests.models.q3d.helpers import scene

ALPHA = 1e-3


def within(sim, err, theory):
    """Largest |sim - theory|/err against the Bonferroni threshold over the points."""
    z = stats.norm.ppf(1.0 - ALPHA / (2 * sim.size))
    pulls = np.abs(sim - theory) / err
    return float(pulls.max()), z


@pytest.mark.parametrize("lattice", ["square", "triangular"])
@pytest.mark.parametrize("boundary", ["periodic", "open"])
def test_fixed_q_response_is_the_lattice_kernel(lattice, boundary):
    s = scene(width=10, height=9, lattice=lattice, q={"family": "fixed"}, boundary=boundary, realisations=32,
              depths=[1, 4, 9], corr=False)
    ds = grainstress.run(s).dataset
    exact = mean_response(lattice, 10, [1, 4, 9], (5, 5), periodic=boundary == "periodic")
    for d in (1, 4, 9):
        np.testing.assert_allclose(ds.response_xy_mean.sel(response_depth=d).values, exact[d], rtol=0, atol=1e-13)


@pytest.mark.parametrize("lattice,N", [("square", 4), ("triangular", 3)])
def test_disordered_mean_response_and_centroid_wandering(lattice, N):
    W, H = 16, 16
    s = scene(width=W, height=H, lattice=lattice, realisations=256, batch=256, depths=[4, H], corr=False, hist=False)
    ds = grainstress.run(s).dataset
    exact = mean_response(lattice, W, [4, H], (W // 2, W // 2))
    for d in (4, H):
        g0 = exact[d]
        body = g0 > 1e-3 * g0.max()     # the tails: a handful of realisations carry them, not Gaussian
        worst, z = within(ds.response_xy_mean.sel(response_depth=d).values[body],
                          ds.response_xy_sem.sel(response_depth=d).values[body], g0[body])
        assert worst < z, f"<G> at d={d}: max pull {worst:.2f} > {z:.2f}"
    theory = centroid_wandering(lattice, qq_moments("uniform", N), H)
    sim, err = ds.centroid_r2_mean.values[1:], ds.centroid_r2_sem.values[1:]    # depth 1: exactly 0
    worst, z = within(sim, err, theory[1:])
    assert worst < z, f"centroid wandering: max pull {worst:.2f} > {z:.2f}"
    assert ds.centroid_r2_mean.values[0] == 0.0
