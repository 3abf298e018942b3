"""Figure ``corr3D`` at a CI size: C(r, t) under a random overload peaks near r = 2ct, where the lattice says.

Scene: the built-in ``corr3d`` (2+1-D three-leg model, triangular layers, p uniform on [0, 0.2] per
grain, random overload of variance 1, no grain weight) shrunk to 48 × 48 layers, t = 12, 640
realisations in 5 independent sub-ensembles (seeds 3..7).

* C(r) agrees bin by bin with the exact lattice covariance (``theory.tensorial3d.covariance``, exact
  because p is independent of the forces it acts on): |sim - exact| < 5 standard errors, the error
  bar of each bin being the spread of C(r) between the realisations (``corr_radial_sem``).
* The peak position (parabola through the top three bins) of the sub-ensembles' mean agrees with the
  exact lattice's within 5 standard errors of the mean of the sub-ensembles' own peak positions (their
  spread; the estimator is smooth in C, so its spread measures its error).
* Theory against theory (deterministic): the exact lattice peak lies beyond 2ct, at
  2ct + 0.779·√(2γt) (the smoothed front of the 2+1-D cosine propagator, γ the lattice's own
  diffusion) within 0.15 spacing, about three times the lattice corrections beyond small κ measured
  at t = 8..32 (0.008 to 0.054, the largest at this scene's t = 12 on 48 × 48); 2D's Cohv has its
  peak on 2ct itself.
"""
import numpy as np
import pytest

import grainstress
from grainstress.report.layer_figures import bin_radii
from grainstress.scene import builtin_scene
from grainstress.theory import tensorial3d as t3

W, DEPTH, LAG, RUNS, PER_RUN = 48, 13, 22, 5, 128


@pytest.fixture(scope="module")
def runs():
    s = builtin_scene("corr3d").replace(**{"silo.width": W, "silo.height": DEPTH, "observe.depths": [DEPTH],
                                           "observe.correlation.max_lag": LAG, "ensemble.realisations": PER_RUN})
    return s, [grainstress.run(s, **{"ensemble.seed": 3 + k}).dataset for k in range(RUNS)]


def exact_C(s):
    co = t3.three_leg(0.5 * s.model.p.p_max, s.model.tan_psi)
    C = t3.covariance(s.model.lattice, W, [DEPTH], s.model.tan_psi, **co, noise="p",
                      variance=s.model.p.p_max ** 2 / 12.0)[DEPTH]
    return t3.radial_average(C, s.model.lattice, LAG), co


def test_correlation_is_the_exact_lattice_covariance(runs):
    s, dss = runs
    exact, _ = exact_C(s)
    for ds in dss:
        C = ds.correlation_radial.sel(corr_depth=DEPTH).values
        sem = ds.corr_radial_sem.sel(corr_depth=DEPTH).values
        assert np.all(np.abs(C - exact) < 5.0 * sem), np.abs((C - exact) / sem).max()


def test_peak_sits_where_the_lattice_puts_it_near_2ct(runs):
    s, dss = runs
    exact, co = exact_C(s)
    r = bin_radii(s.model.lattice, LAG)
    t = DEPTH - 1
    c = np.sqrt(co["eta"]) / s.model.tan_psi
    Cs = np.array([ds.correlation_radial.sel(corr_depth=DEPTH).values for ds in dss])
    own = np.array([t3.peak_position(r, C, c * t) for C in Cs])
    sem = own.std(ddof=1) / np.sqrt(RUNS)
    sim, lat = t3.peak_position(r, Cs.mean(axis=0), c * t), t3.peak_position(r, exact, c * t)
    assert abs(sim - lat) < 5.0 * sem + 1e-3, (sim, lat, sem)
    gamma = t3.bare_gamma(s.model.lattice, tan_psi=s.model.tan_psi, **co)
    front = 2 * c * t + t3.FRONT_PEAK * np.sqrt(2 * gamma * t)
    assert lat > 2 * c * t + 0.5
    assert abs(lat - front) < 0.15, (lat, front, 2 * c * t)
