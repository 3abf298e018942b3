"""Both force components are conserved on every row (eqs. ``equiF1bis``/``equiF2bis`` in conservation form).

Each parent emits exactly what it holds, whatever its own coefficients (the
middle leg takes the remainder, :func:`formulae.tensorial.emit_rest`), so
with periodic sides ΣF_x is the same on every row and ΣF_t grows by
W·w_g per row; with open sides the outflow closes both balances.

Tolerances.  float64: 1e-12 relative to Σ(|F_t| + |F_x|) of the row (a row
total of a few hundred terms, each a sum of four, is good to a few ulps).
float32, per row: |gap| ≤ 5·ε32·Σ(|F_t| + |F_x|): a parent's legs sum to F up
to 2 roundings (T(+1) + T(-1), then the remainder) and a child adds 4 terms
(3 roundings).  Measured: 0.52·ε32 at worst over 10^5 rows.

Growth with depth in float32 (three-leg, p uniform in [0, 1] per grain,
tan ψ = 0.8, width 8, 2 realisations, w_g = 1; the relative error of the row
total ΣF_t against the exact W·d, and |ΣF_x| over ΣF_t; measured with
:func:`drift`, i.e. ``test_float32_drift_over_1e5_rows``)::

    depth     ΣF_t rel. error   |ΣF_x|/ΣF_t    ΣF_t error / (ε32·√depth)
    10        3.0e-08           2.2e-09        0.08
    100       3.8e-08           2.5e-08        0.03
    1000      4.0e-07           3.1e-08        0.11
    10^4      5.7e-07           2.7e-07        0.05
    10^5      2.6e-06           3.8e-07        0.07

i.e. 0.03-0.2·ε32·√depth (22 ε32 at depth 10^5; with tan ψ = 1 the same
silo gives 6.8e-06, and the random symmetric model, c0 = 0.7, σ = 0.3,
noise redrawn every 100 rows, 4.6e-06 and 4.5e-07): the per-row roundings
are unbiased and add up as a random walk, far inside the linear worst case
5·ε32·depth.  Meanwhile max|F_t| reaches 2.4e5 and max|F_x| 1e5 in this
narrow silo (mean σzz = 10^5).
"""
import numpy as np
import pytest

from tests.helpers.tensorial import abs_sums, rows, sums, tscene

EPS32 = float(np.finfo(np.float32).eps)

MODELS = {
    "three-leg-pM1": {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}, "tan_psi": 0.8},
    "random-symmetric-gauss": {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.25, "distribution": "gaussian",
                               "tan_psi": 1.2},
    "random-symmetric-angle": {"kind": "random_symmetric", "c0": 0.5, "sigma": 0.5, "distribution": "angle",
                               "tan_psi": 1.5},
    "mu-model": {"kind": "mu_model", "c0": 0.5, "sigma": 0.4, "on": "mu_prime", "spread_t": 0.7, "spread_x": 0.9},
    "double-scalar": {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.2, "sigma2": 0.3, "corr_rows": 3,
                      "corr_columns": 2},
    "de-gennes-all-random-side": {
        "kind": "de_gennes", "tan_psi": 1.5,
        "eta": {"kind": "random", "mean": 0.6, "sigma": 0.3, "distribution": "gaussian", "clip": 2.0},
        "eta_prime": {"kind": "random", "mean": 1.0, "sigma": 0.2},
        "mu": {"kind": "side", "value": 0.2},
        "mu_prime": {"kind": "random", "mean": 0.0, "scale": 0.3, "sigma": 0.5}},
}


def worst_gap(scene):
    W, wg = scene.silo.width, scene.load.grain_weight
    worst = 0.0
    for t, f, c, new, lost in rows(scene):
        out_t = 0.0 if lost is None else lost[0].sum(axis=1)
        out_x = 0.0 if lost is None else lost[1].sum(axis=1)
        norm = abs_sums(*new)
        gap_t = np.abs(sums(new[0]) - (sums(f[0]) + W * wg - out_t)) / norm
        gap_x = np.abs(sums(new[1]) - (sums(f[1]) - out_x)) / norm
        worst = max(worst, float(gap_t.max()), float(gap_x.max()))
        assert np.isfinite(new[0]).all() and np.isfinite(new[1]).all()
    return worst


@pytest.mark.parametrize("boundary", ["periodic", "open"])
@pytest.mark.parametrize("model", list(MODELS.values()), ids=list(MODELS))
def test_both_components_conserved_on_every_row_float64(model, boundary):
    s = tscene(model, silo={"width": 24, "height": 60, "boundary": boundary},
               load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}, ensemble={"realisations": 6})
    assert worst_gap(s) <= 1e-12


@pytest.mark.parametrize("model", ["three-leg-pM1", "de-gennes-all-random-side"])
def test_both_components_conserved_float32_to_rounding_bound(model):
    s = tscene(MODELS[model], silo={"width": 32, "height": 200, "boundary": "open"}, ensemble={"realisations": 4},
               run={"backend": "numpy", "precision": "float32"})
    assert worst_gap(s) <= 5 * EPS32


def drift(height, realisations=2, width=8):
    """(depths, relative error of ΣF_t vs W·d, |ΣF_x|/ΣF_t, worst per-row gap) for the three-leg p_M = 1 silo."""
    s = tscene(MODELS["three-leg-pM1"], silo={"width": width, "height": height},
               ensemble={"realisations": realisations},
               observe={"profile": False}, run={"backend": "numpy", "precision": "float32"})
    marks, err_t, err_x, worst = [], [], [], 0.0
    for t, f, c, new, lost in rows(s):
        d = t + 2
        norm = abs_sums(*new)
        worst = max(worst, float((np.abs(sums(new[0]) - sums(f[0]) - width) / norm).max()),
                    float((np.abs(sums(new[1]) - sums(f[1])) / norm).max()))
        if d in (10, 100, 1000, 10_000, 100_000) or d & (d - 1) == 0 or d == height:
            exact = width * d
            marks.append(d)
            err_t.append(float(np.abs(sums(new[0]) - exact).max() / exact))
            err_x.append(float(np.abs(sums(new[1])).max() / exact))
    return np.array(marks), np.array(err_t), np.array(err_x), worst


def _check_drift(marks, err_t, err_x, worst):
    assert worst <= 5 * EPS32
    # the rigorous bound is linear (5 ε32 per row); the measured growth is a random walk, ~0.2 ε32 √d:
    # allow 10 times that (empirical, from the table in the module docstring)
    assert (err_t <= 2 * EPS32 * np.sqrt(marks) + 2 * EPS32).all(), (marks, err_t / EPS32)
    assert (err_x <= 2 * EPS32 * np.sqrt(marks) + 2 * EPS32).all(), (marks, err_x / EPS32)


def test_float32_drift_over_1e4_rows_is_a_random_walk():
    _check_drift(*drift(10_000))


@pytest.mark.slow
def test_float32_drift_over_1e5_rows():
    # ~20 s on the NumPy reference: deselected in CI (-m "not slow"), run in the slow/GPU suite
    _check_drift(*drift(100_000))
