"""``compare`` on the q-model: CI-sized scenes pass every comparison that applies, and a tampered result
or a deliberately wrong theory fails.

Tolerances are the verdict's (grainstress/comparison.py): Bonferroni at α = 1e-3 per comparison, so a
correct theory fails one of the ~25 comparisons below by chance with probability < 2.5 %·(a few
seeds tried: none did); allowances as stated in grainstress/models/q/compare_laws.py.  The tampered
results move the simulation by 10-50 %, i.e. many standard errors at these sizes ([x]² has
sd ≈ mean: its standard error is ~6 % of the mean at 640 realisations).
"""
import numpy as np
import pytest

from grainstress.models.q import compare_laws

from .helpers import assert_all_pass, by_name, run, scaled, verdicts, with_plan


@pytest.fixture(scope="module")
def periodic():
    return run({"silo": {"width": 64, "height": 48}, "ensemble": {"realisations": 640, "seed": 8},
                "observe": {"depths": [48], "histogram": {"bins": 20, "u_max": 5.0},
                            "response": {"depths": [12, 48], "samples": 0}}, "run": {"backend": "numpy"}})


@pytest.fixture(scope="module")
def deep():
    return run({"silo": {"width": 64, "height": 256}, "ensemble": {"realisations": 640, "seed": 5},
                "observe": {"depths": [64, 256], "histogram": {"bins": 30, "u_max": 6.0}, "profile": False},
                "run": {"backend": "numpy"}})


def test_periodic_silo_passes_profile_response_centroid_and_histogram(periodic):
    assert_all_pass(periodic, {"profile <w>(d)", "response G(x, d=12)", "response G(x, d=48)",
                               "centroid <[x]^2>(d)", "P(u) at d=48"})


def test_tampered_response_and_centroid_fail(periodic):
    v = verdicts(scaled(periodic, "response", 1.15))
    assert v["response G(x, d=12)"] is False and v["response G(x, d=48)"] is False
    assert verdicts(scaled(periodic, "centroid2", 1.5))["centroid <[x]^2>(d)"] is False


def test_gamma_law_with_finite_depth_allowance_passes_and_the_wrong_N_fails(deep, monkeypatch):
    c = by_name(deep)["P(u) at d=256"]
    assert c.dof == 19 and c.verdict().passed is True            # 20 granules of 32 realisations
    assert c.allow == pytest.approx(2.2 / 16 * c.theory.max())
    assert by_name(deep)["P(u) at d=64"].verdict().passed is True
    from scipy import stats
    wrong = lambda plan: ("Gamma law of parameter N+1", lambda u: stats.gamma.cdf(u, a=3, scale=1 / 3))
    monkeypatch.setattr(compare_laws, "_law", wrong)
    assert by_name(deep)["P(u) at d=256"].verdict().passed is False


@pytest.fixture(scope="module")
def walls():
    return run({"silo": {"width": 16, "height": 300, "boundary": "absorbing"}, "ensemble": {"realisations": 320, "seed": 3},
                "observe": {"outflow": True, "response": {"depths": [40]}}, "run": {"backend": "numpy"}})


def test_absorbing_walls_mean_profile_outflow_and_response_are_the_averaged_equation(walls):
    assert_all_pass(walls, {"profile <w>(d), absorbing walls", "outflow, left side", "outflow, right side",
                            "response G(x, d=40)"})
    # the walls carry the load: the increments of <w> decay with the slowest lattice mode, over
    # λ ≈ W²/(π² D0) rows, D0 = 1/8 (tests/models/q/test_walls_janssen.py: within 15 %)
    inc = np.diff(by_name(walls)["profile <w>(d), absorbing walls"].theory)[-150:]
    lam = -1.0 / np.mean(np.diff(np.log(inc)))
    assert lam == pytest.approx(16 ** 2 / (np.pi ** 2 / 8), rel=0.15)
    assert verdicts(scaled(walls, "outflow", 1.1))["outflow, left side"] is False


@pytest.fixture(scope="module")
def pile():
    H = 200
    return run({"silo": {"width": 2 * H + 20, "height": H}, "model": {"q": {"family": "fixed"}, "bias": {"V0": 0.3, "noise": 0.5}},
                "pile": {"slope_deg": 45}, "ensemble": {"realisations": 96, "seed": 1},
                "observe": {"depths": [H // 2, H], "pressure": True, "profile": False}, "run": {"backend": "numpy"}})


def test_biased_pile_is_the_averaged_equation_and_eq_epe(pile):
    assert_all_pass(pile, {"pressure w(x), d=100", "pressure w(x), d=200", "pile w(x) vs eq. epe, d=200"})


def test_biased_pile_against_another_V0_fails(pile):
    v = verdicts(with_plan(pile, bias_v0=0.4))
    assert v["pile w(x) vs eq. epe, d=200"] is False and v["pressure w(x), d=200"] is False


def test_bounded_q_histogram_is_the_mean_field_fixed_point_and_another_q_max_fails():
    res = run({"silo": {"width": 256, "height": 256}, "model": {"q": {"family": "bounded", "q_max": 0.75}},
               "ensemble": {"realisations": 320, "seed": 3},
               "observe": {"depths": [256], "histogram": {"bins": 40, "u_max": 4.0}, "profile": False},
               "run": {"backend": "numpy"}})
    assert_all_pass(res, {"P(u) at d=256"})
    other = type(res.plan.family)("bounded", 2, lam=(0.9 - 0.5) / 0.5)         # q_max = 0.9
    assert verdicts(with_plan(res, family=other))["P(u) at d=256"] is False
