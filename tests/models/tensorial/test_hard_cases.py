"""Hard cases stay finite and conservative; the stability bound is enforced exactly where it lies.

Bound (grainstress.models.tensorial.stability, von Neumann on the 2×2 amplification
matrix M(k)): for d_t = d_x = d, (τ/a)·c ≤ √d with c the largest
characteristic speed; for μ = μ' = 0, (τ/a)²ηη' ≤ (d_t + d_x)/2.  Checked at
the mean coefficients and at the corners of the box of extreme noise values.
A scene exactly on the bound runs and stays finite; one relative 1e-9 beyond
is refused with the bound in the message.  Conservation tolerance: float64,
1e-12 relative (as in test_force_conservation).
"""
import numpy as np
import pytest

import grainstress
from grainstress.models.tensorial.numpy import TKernel
from grainstress.models.registry import plan_from_scene
from grainstress.scene import SceneError

from tests.helpers.tensorial import tscene

SQ3 = np.sqrt(3.0)
# μ model, c0 = 1/2, μ = c0·v with |v| <= 1: c = |μ|/2 + √(μ²/4 + c0²) = 1/4 + √(5/16);
# d = c² puts it on the bound
MU_C = 0.25 + np.sqrt(0.3125)
MU_D = MU_C * MU_C


def run_finite_and_conservative(model, width=32, height=400, realisations=32):
    s = tscene(model, silo={"width": width, "height": height}, load={"grain_weight": 1.0},
               ensemble={"realisations": realisations, "seed": 9},
               observe={"response": {"depths": [height]}, "depths": [height], "histogram": {"u_max": 6.0}})
    ds = grainstress.run(s).dataset
    d = np.arange(1, height + 1)
    for name in ds.data_vars:
        # (peak estimators divide by a half's mass, which can vanish once the rays wrap around the silo)
        if (name.endswith("_mean") or name.endswith("_m2")) and not name.startswith("peak_"):
            assert np.isfinite(ds[name].values).all(), name
    # every site of every realisation: <F_t> = depth·w_g and <F_x> = 0 exactly (periodic)
    np.testing.assert_allclose(ds.profile_mean.values, d, rtol=1e-12)
    np.testing.assert_allclose(ds.profile_shear_mean.values, 0.0, atol=1e-12 * height)
    assert abs(float(ds.response_mean.sum()) - 1.0) < 1e-12 and abs(float(ds.response_shear_mean.sum())) < 1e-12
    return ds


def test_three_leg_with_p_max_1_arches_but_stays_conservative():
    ds = run_finite_and_conservative({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}})
    assert float(ds.hist_negative_fraction.max()) > 0.0       # grains bearing on one leg: negative forces appear


@pytest.mark.parametrize("model", [
    # η = c0²(1 + v) with v down to -(1 - 1e-6): the local cone almost closes (c -> 0)
    {"kind": "random_symmetric", "c0": 0.7, "sigma": (1 - 1e-6) / SQ3, "distribution": "uniform"},
    {"kind": "random_symmetric", "c0": 0.7, "sigma": (1 - 1e-6) / 3.0, "distribution": "gaussian"},
    # the angle recipe at the largest Δ the lattice cone allows: c0 tan(π/4 (1 + Δ)) <= tan ψ
    {"kind": "random_symmetric", "c0": 0.5, "sigma": 4 * np.arctan(2.0) / np.pi - 1 - 1e-9, "distribution": "angle"},
    {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.5, "corr_rows": 16, "corr_columns": 4},
], ids=["uniform-cone-closing", "gaussian-cone-closing", "angle-largest-delta", "correlated-strong"])
def test_disorder_near_the_closing_of_the_cone_stays_finite_and_conservative(model):
    run_finite_and_conservative(model)


@pytest.mark.parametrize("model", [
    {"kind": "de_gennes", "eta": 1.0, "tan_psi": 1.0},                                         # LF at c τ/a = 1
    {"kind": "de_gennes", "eta": 4.0, "eta_prime": 0.25, "tan_psi": 1.0},
    {"kind": "random_symmetric", "c0": np.sqrt(0.5), "sigma": 1.0 / SQ3},                     # η in (0, 1): both ends
    {"kind": "random_symmetric", "c0": np.sqrt(0.5), "sigma": 1.0 / 3.0, "distribution": "gaussian", "clip": 3.0},
    {"kind": "de_gennes", "eta": 0.8, "spread_t": 0.6, "spread_x": 1.0, "tan_psi": 1.0},       # r²ηη' = (d_t+d_x)/2
    {"kind": "mu_model", "c0": 0.5, "sigma": 1.0 / SQ3, "spread_t": MU_D, "spread_x": MU_D},
], ids=["lf", "lf-eta-etaprime", "uniform", "gaussian-clip", "unequal-spreads", "mu-model"])
def test_parameters_exactly_at_the_stability_bound_run_and_stay_finite(model):
    run_finite_and_conservative(model, height=2000, realisations=8)


BEYOND = 1.0 + 1e-9
REFUSED = [
    ({"kind": "de_gennes", "eta": BEYOND, "tan_psi": 1.0},
     "needs (tau/a)*c <= sqrt(d)", "sqrt(1)*tan_psi = 1, got c = 1.0000000005"),
    ({"kind": "random_symmetric", "c0": np.sqrt(0.6), "sigma": (2.0 / 3.0) / SQ3 * BEYOND},
     "at the extreme values of the random coefficients", "<= sqrt(1)*tan_psi = 1, got c = 1.0000000"),
    ({"kind": "random_symmetric", "c0": 0.5, "sigma": 4 * np.arctan(2.0) / np.pi - 1 + 1e-8, "distribution": "angle"},
     "at the extreme values of the random coefficients", "<= sqrt(1)*tan_psi = 1, got c = 1.0000000"),
    ({"kind": "de_gennes", "eta": 0.8 * BEYOND, "spread_t": 0.6, "spread_x": 1.0, "tan_psi": 1.0},
     "needs (tau/a)^2*eta*eta_prime <= (spread_t + spread_x)/2", "<= tan_psi*sqrt(0.8) = 0.894427"),
    ({"kind": "mu_model", "c0": 0.5, "sigma": 1.0 / SQ3 * BEYOND, "spread_t": MU_D, "spread_x": MU_D},
     "needs (tau/a)*c <= sqrt(d)", f"*tan_psi = {MU_C:.6g}, got c = {MU_C:.9f}"),
    ({"kind": "mu_model", "c0": 0.5, "sigma": 1.0, "spread_t": 0.3, "spread_x": 0.9},
     "needs max_k |lambda(M(k))| <= 1", "at the extreme values"),
]


@pytest.mark.parametrize("model,why,bound", REFUSED,
                         ids=["lf", "uniform", "angle", "unequal-spreads", "mu-model", "mu-model-numeric"])
def test_parameters_just_beyond_the_bound_are_refused_with_the_bound(model, why, bound):
    with pytest.raises(SceneError) as info:
        tscene(model)
    (msg,) = info.value.problems
    assert msg.startswith("model: unstable lattice scheme at ") and why in msg and bound in msg, msg


def test_three_leg_checkerboard_mode_is_marginal():
    """At k = π the three-leg eigenvalues are 2p - 1 (F_t) and -1 (F_x): the staggered F_x mode lives forever."""
    s = tscene({"kind": "three_leg", "p": 0.3}, silo={"width": 16, "height": 2}, load={"grain_weight": 0.0},
               ensemble={"realisations": 1})
    k = TKernel(plan_from_scene(s))
    rs = np.arange(1)
    chk = (-1.0) ** np.arange(16)[None, :]
    f = (0.0 * chk, chk.copy())
    for t in range(1000):
        f, _ = k.emit(f, k.coefficients(rs, t), 0.0)
    np.testing.assert_array_equal(f[1], chk)                 # (-1)^1000 = 1: exactly the initial mode
    np.testing.assert_array_equal(f[0], 0.0)
    f = (chk.copy(), 0.0 * chk)
    f, _ = k.emit(f, k.coefficients(rs, 0), 0.0)
    np.testing.assert_allclose(f[0], (2 * 0.3 - 1) * chk, rtol=1e-15)
