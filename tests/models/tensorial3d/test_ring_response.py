"""Without disorder the response to a point force is a ring of radius c0·t, exactly as the lattice says.

The 2D three-leg model's two δ peaks at x = ±c0 t become, in 2+1 D, the response of the 2+1-D wave
equation ∂_tt σzz = c0²∇²σzz: R = ∂_t G with G = θ(c0 t - r)/(2π c0 (c0²t² - r²)^½) (the paper's
footnote ``3D`` quotes G's form), a positive front at r = c0·t over a *negative* interior, of
total mass 1 and second moment ∫r²R = 2c0²t² (twice the ring's c0²t², because of the negative
inside).  On the lattice, exactly (``grainstress/theory/tensorial3d.py``):

* the simulated response is the lattice's own, computed independently in Fourier space
  (M(κ)^t by FFT): equal to 1e-13 (float64 rounding of ~t·n terms per site, relative to the peak);
* Σ_sites g_t = 1 and S(t) = Σ|r|²g_t = (1 - p)·t² = 2(c0 t/tan ψ)² in-layer spacings² at every
  depth, for both stars and any p, ψ: the ring radius √(S/2) is c0·t/tan ψ to 1e-12 (``ring_radius``);
* the radial profile is positive on the ring and negative inside it: its maximum lies in
  [c0 t, c0 t + 3(2γt)^½ + 1] (the front smoothed by the lattice's own γ, ``bare_gamma``) and every
  annulus with r < c0 t - 3(2γt)^½ - 1 is negative; the horizontal force points outwards there.
"""
import numpy as np
import pytest

import grainstress
from grainstress.theory import tensorial3d as t3

from tests.conftest import make_scene

W, H = 48, 21
SRC = (20, 27)
DEPTHS = [2, 6, 13, 21]


def run(model, realisations=1, width=W, height=H, depths=DEPTHS):
    s = make_scene(model=model, silo={"width": width, "height": height},
                   observe={"response": {"depths": depths, "source": SRC[0], "source_y": SRC[1], "samples": 1}},
                   ensemble={"realisations": realisations})
    return grainstress.run(s)


CASES = [
    {"kind": "three_leg_3d", "lattice": "square", "p": 0.0, "tan_psi": 1.0},
    {"kind": "three_leg_3d", "lattice": "square", "p": 0.35, "tan_psi": 1.6},
    {"kind": "three_leg_3d", "lattice": "triangular", "p": 0.0, "tan_psi": 0.7},
    {"kind": "three_leg_3d", "lattice": "triangular", "p": 0.5, "tan_psi": 1.0},
]
IDS = ["square-p0", "square-p0.35", "triangular-p0", "triangular-p0.5"]


@pytest.mark.parametrize("model", CASES, ids=IDS)
def test_response_is_the_exact_lattice_ring(model):
    res = run(model)
    ds, p = res.dataset, res.plan
    co = t3.three_leg(model["p"], model["tan_psi"])
    exact = t3.mean_response(p.lattice, W, DEPTHS, SRC, model["tan_psi"], **co)
    for d in DEPTHS:
        g = ds.response_xy_mean.sel(response_depth=d).values
        np.testing.assert_allclose(g, exact[d][0], rtol=0, atol=1e-13 * np.abs(exact[d][0]).max())
        assert abs(g.sum() - 1.0) < 1e-13
    t = np.arange(H, dtype=float)
    S = ds.response_r2_mean.values
    np.testing.assert_allclose(S, (1.0 - model["p"]) * t * t, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(S, t3.second_moment(t, **{k: co[k] for k in ("spread_t", "eta")},
                                                   tan_psi=model["tan_psi"]), rtol=1e-12, atol=1e-12)
    ring = p.c0 / p.tan_psi * t
    np.testing.assert_allclose(ds.ring_radius.values, ring, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ds.cone_speed.values[1:], p.c0, rtol=1e-12)


@pytest.mark.parametrize("model", CASES, ids=IDS)
def test_ring_is_positive_over_a_negative_interior(model):
    res = run(model, width=64, height=33, depths=[33])        # t = 32: the ring well clear of the source
    ds, p = res.dataset, res.plan
    co = t3.three_leg(model["p"], model["tan_psi"])
    gamma = t3.bare_gamma(p.lattice, tan_psi=model["tan_psi"], **co)
    for d in (33,):
        t = d - 1
        rc = p.c0 / p.tan_psi * t
        width = 3.0 * np.sqrt(2.0 * gamma * t) + 1.0
        prof = ds.response_radial_mean.sel(response_depth=d).values       # annulus k: k <= r < k + 1
        k = np.arange(prof.size)
        peak = int(np.argmax(prof))
        assert rc - 1.0 <= peak <= rc + width, (d, peak, rc, width)
        inside = k + 1 < rc - width
        assert inside.sum() >= 3 and np.all(prof[inside] < 0), (d, prof[inside])
        shear = ds.response_shear_radial_mean.sel(response_depth=d).values
        assert shear[peak] > 0


def test_random_p_mean_response_is_the_mean_p_ring_within_error_bars():
    """Itô: a grain's p is independent of the forces it acts on, so <g> propagates with the mean p̄ exactly.
    Tolerance: 5 standard errors of the ensemble mean per site (the between-realisation spread), and
    <S>(t) = (1 - p̄)t² within 5 of its standard errors."""
    model = {"kind": "three_leg_3d", "lattice": "square", "p": {"kind": "uniform", "p_max": 0.8}}
    res = run(model, realisations=192)
    ds = res.dataset
    exact = t3.mean_response("square", W, DEPTHS, SRC, 1.0, **t3.three_leg(0.4, 1.0))
    for d in DEPTHS[1:]:
        g = ds.response_xy_mean.sel(response_depth=d).values
        sem = ds.response_xy_sem.sel(response_depth=d).values
        reached = sem > 0
        z = (g - exact[d][0])[reached] / sem[reached]
        assert np.abs(z).max() < 5.0, (d, np.abs(z).max())
    t = np.arange(H, dtype=float)
    S, sem = ds.response_r2_mean.values[1:], ds.response_r2_sem.values[1:]
    assert np.all(np.abs(S - 0.6 * t[1:] ** 2) < 5.0 * sem)
