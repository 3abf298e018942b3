"""Without disorder the response is two δ peaks at x = ±c0·t (eq. ``G0vectreal``), exactly, on the lattice.

Which parameters give exact δ peaks: in characteristic variables
σ± = c0F_t ± F_x, a scheme with d_t = d_x = d sends σ+ to its children with
weights ½(d - c0τ/a), 1 - d, ½(d + c0τ/a) (and σ- mirrored).  A δ stays a δ
only if two of the three vanish: d = 1 and c0·τ/a = 1, i.e. the stress cone
*is* the lattice cone and the peaks move one column per row (x = ±t columns,
c0 = tan ψ).  That is exactly the stability bound (marginal: |λ(M(k))| = 1
for every k), and for the three-leg model it is p = 0 (c0² = tan²ψ), for any
ψ.  Then R = ½[δ(x - t) + δ(x + t)] and R_s = (c0/2)[δ(x - t) - δ(x + t)]
(eq. ``R'`` at σ = 0); the values checked below are bit-exact (0.5 and c0/2
are produced exactly by the emission rule when d = 1).

Off the bound the peaks spread, but the second moment stays exact:
Σ_x x²R(x,t) = (c0·t·τ/a)² + (d_t - (c0τ/a)²)·t columns² (μ = μ' = 0), the
second term being the lattice's bare diffusion (design note, "second
moment").  For the three-leg model d_t = 1 - p = (c0τ/a)², so there is none:
Σx²R = (1 - p)t² exactly, while R itself dips slightly below zero.
Tolerance: float64 rounding of sums of ~100 terms, 1e-12 relative.
"""
import numpy as np
import pytest

import grainstress

from tests.helpers.tensorial import tscene

W, H, SRC = 96, 41, 40


def response(model, depths=(1, 2, 11, H), **obs):
    s = tscene(model, silo={"width": W, "height": H}, load={"grain_weight": 1.0},
               observe={"response": {"depths": list(depths), "source": SRC}, **obs}, ensemble={"realisations": 3})
    return grainstress.run(s)


def delta(x):
    out = np.zeros(W)
    out[(SRC + x) % W] = 1.0
    return out


@pytest.mark.parametrize("model,c0", [
    ({"kind": "three_leg", "p": 0.0, "tan_psi": 1.0}, 1.0),
    ({"kind": "three_leg", "p": 0.0, "tan_psi": 2.0}, 2.0),
    ({"kind": "three_leg", "p": 0.0, "tan_psi": 0.6}, 0.6),
    ({"kind": "de_gennes", "eta": 0.25, "eta_prime": 4.0, "tan_psi": 1.0}, 1.0),     # c0 = √(ηη') = 1
    ({"kind": "de_gennes", "eta": 0.36, "tan_psi": 0.6}, 0.6),                       # Lax–Friedrichs at the bound
], ids=["three-leg-tan1", "three-leg-tan2", "three-leg-tan0.6", "de-gennes-eta-etaprime", "lax-friedrichs"])
def test_response_is_two_delta_peaks_at_plus_minus_c0_t(model, c0):
    res = response(model)
    ds = res.dataset
    eta_p = res.plan.coef["eta_prime"].mean
    for d in (1, 2, 11, H):
        t = d - 1
        R = ds.response_mean.sel(response_depth=d).values
        Rs = ds.response_shear_mean.sel(response_depth=d).values
        if t == 0:
            np.testing.assert_array_equal(R, delta(0))
            continue
        np.testing.assert_array_equal(R, 0.5 * (delta(t) + delta(-t)))
        # F_x = ±c0 F_t/η' on the two rays (σ∓ = 0 there); c0/2 for η' = 1
        np.testing.assert_allclose(Rs, 0.5 * c0 / eta_p * (delta(t) - delta(-t)), rtol=1e-15, atol=0)
    # peak estimators: X_± = ±t exactly, no width, c_R = c0 at every depth
    np.testing.assert_array_equal(ds.peak_x_mean.values[:, 1], np.arange(H))
    np.testing.assert_array_equal(ds.peak_x_mean.values[:, 0], -np.arange(H))
    np.testing.assert_array_equal(ds.peak_width.values, 0.0)
    # and a zero width has a zero error bar, not 0/0 (on CUDA Taichi gave NaN here before
    # results.py wrote the error bar as sqrt(w² + δs) - w)
    np.testing.assert_array_equal(ds.peak_width_sem.values, 0.0)
    np.testing.assert_allclose(ds.cone_speed.values[1:], c0, rtol=1e-15)


@pytest.mark.parametrize("model", [
    {"kind": "three_leg", "p": 0.3, "tan_psi": 1.0},
    {"kind": "three_leg", "p": 0.75, "tan_psi": 0.5},
    {"kind": "de_gennes", "eta": 0.25, "tan_psi": 1.0},                               # LF, c0τ/a = 1/2
    {"kind": "de_gennes", "eta": 0.3, "eta_prime": 0.5, "spread_t": 0.6, "spread_x": 0.2, "tan_psi": 0.9},
], ids=["three-leg-p0.3", "three-leg-p0.75", "lax-friedrichs-half", "de-gennes-unequal-spreads"])
def test_response_second_moment_is_c0t_squared_plus_bare_diffusion(model):
    res = response(model)
    p = res.plan
    rc2 = p.r ** 2 * p.coef["eta"].mean * p.coef["eta_prime"].mean       # (c0 τ/a)²
    x = np.arange(W) - SRC
    for d in (2, 11, H):
        t = d - 1
        R = res.dataset.response_mean.sel(response_depth=d).values
        Rs = res.dataset.response_shear_mean.sel(response_depth=d).values
        assert abs(R.sum() - 1.0) < 1e-13 and abs(Rs.sum()) < 1e-13     # both components conserved
        np.testing.assert_allclose((x * R).sum(), 0.0, atol=1e-12)
        # first moment of the shear response: Σ x R_s = (τ/a)·η·t (columns)
        np.testing.assert_allclose((x * Rs).sum(), p.r * p.coef["eta"].mean * t, rtol=1e-12)
        np.testing.assert_allclose((x * x * R).sum(), rc2 * t * t + (p.spread_t - rc2) * t, rtol=1e-12)


def test_three_leg_with_middle_leg_has_no_bare_diffusion_but_dips_below_zero():
    res = response({"kind": "three_leg", "p": 0.3, "tan_psi": 1.0})
    R = res.dataset.response_mean.sel(response_depth=H).values
    x = np.arange(W) - SRC
    np.testing.assert_allclose((x * x * R).sum(), 0.7 * (H - 1) ** 2, rtol=1e-12)
    assert R.min() < -1e-5                                    # measured -1.3e-4 at t = 100
    assert abs(x[np.argmax(R)]) == pytest.approx(np.sqrt(0.7) * (H - 1), abs=1.5)
