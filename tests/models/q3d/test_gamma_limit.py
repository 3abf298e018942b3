"""Uniform q on 2+1-D lattices: P(u) approaches the Gamma(N) law of eq. ``exptail`` with depth, as the exact
second moments of the lattice say it must.

Independent estimate: the exact recursion of the covariance K_t(Δ) = <w_i w_{i+Δ}> - <w>² on the
periodic layer (:func:`grainstress.theory.layers.weight_covariance`: the q's of a row are
independent of the weights they split), which gives var(u)(d) = K_d(0)/<w>_d² and the connected
correlation C(r, d) at every depth, with no simulation.

* The simulated C(r, d) (``correlation_radial``, whose r = 0 bin is var(w)) equals the recursion
  within z standard errors over realisations (z: two-sided Bonferroni quantile at family-wise
  level 1e-3 over the depths and radii; 512 realisations, normal quantiles).
* var(u) tends to 1/N, the Gamma(N) variance: the recursion gives, on 64 x 64 layers,
  1/N - var(u) = (a + b ln d)/d with b = 0.205 (square, N = 4) and 0.378 (triangular, N = 3) over
  d = 128..512 (the ln d from the 2D return probability of two weight paths); the measured
  correction at d = 512 is 0.0033 and 0.0056.  The test checks that d·(1/N - var(u)) - b·ln d is
  flat to 1 % over those depths, and that var(u) rises to 1/N.
* The histogram of u moves towards Gamma(N) with depth: its L1 distance to the Gamma(N) density
  falls at every depth of 4, 8, 16, 32, by more than its statistical error (the sampling noise
  of an L1 distance of 16 bins from 512 x 256 correlated sites is below 0.01, from the spread of
  the per-granule fractions).
"""
import numpy as np
import pytest
from scipy import stats

import grainstress
from grainstress.theory import pstar_pdf
from grainstress.theory.lattice_walks import qq_moments
from grainstress.theory.layers import radial_covariance, weight_covariance
from tests.models.q3d.helpers import scene

DEPTHS = [2, 4, 8, 16, 32]
SLOPE_B = {"square": 0.205, "triangular": 0.378}


@pytest.mark.parametrize("lattice,N", [("square", 4), ("triangular", 3)])
def test_correlation_and_variance_follow_the_exact_recursion(lattice, N):
    W, H, L = 16, 32, 3
    s = scene(width=W, height=H, lattice=lattice, realisations=512, batch=256, depths=DEPTHS, response=False)
    ds = grainstress.run(s, **{"observe.correlation.max_lag": L}).dataset
    var_u, K = weight_covariance(lattice, W, H, qq_moments("uniform", N), keep=DEPTHS)
    sim = ds.correlation_radial.values
    err = ds.corr_radial_sem.values
    theory = np.stack([radial_covariance(K[d], lattice, L) for d in DEPTHS])
    z = stats.norm.ppf(1.0 - 1e-3 / (2 * sim.size))
    pulls = np.abs(sim - theory) / err
    assert pulls.max() < z, f"C(r, d): max pull {pulls.max():.2f} > {z:.2f} at {np.unravel_index(pulls.argmax(), sim.shape)}"
    # r = 0 is var(w): var(u) = C(0, d)/d² (w_g = 1, no overload)
    np.testing.assert_allclose(theory[:, 0] / np.asarray(DEPTHS, float) ** 2, var_u[np.asarray(DEPTHS) - 1], rtol=1e-12)
    # P(u) approaches Gamma(N): the L1 distance falls with depth, each step beyond its error
    u, du = ds.w_bin.values, float(ds.w_bin.values[1] - ds.w_bin.values[0])
    dist = [float(np.abs(ds.hist_density.sel(hist_depth=d).values - pstar_pdf(u, N)).sum() * du) for d in DEPTHS[1:]]
    noise = [float(np.sqrt((ds.hist_density_sem.sel(hist_depth=d).values ** 2).sum()) * du) for d in DEPTHS[1:]]
    assert max(noise) < 0.01, noise
    for a, b, e in zip(dist, dist[1:], noise[1:]):
        assert b < a - 2 * e, (dist, noise)


@pytest.mark.parametrize("lattice,N", [("square", 4), ("triangular", 3)])
def test_variance_tends_to_the_gamma_law_with_a_log_correction(lattice, N):
    var_u, _ = weight_covariance(lattice, 64, 512, qq_moments("uniform", N))
    d = np.array([128, 256, 512])
    corr = 1.0 / N - var_u[d - 1]
    assert (corr > 0).all() and (np.diff(var_u[16:]) > 0).all()      # var(u) rises to 1/N from below
    flat = d * corr - SLOPE_B[lattice] * np.log(d)
    np.testing.assert_allclose(flat, flat.mean(), rtol=0.01)
