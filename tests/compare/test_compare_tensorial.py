"""``compare`` on the tensorial models: CI-sized scenes pass, a wrong theory or a tampered result fails.

* three-leg, p uniform in [0, 0.5] per grain: <R>, <R_s> are the mean-coefficient lattice (Itô, exact),
  the peaks' speed and widths are the averaged response's within the Cauchy-Schwarz allowance of the
  mass weighting (grainstress/models/tensorial/compare_peaks.py); read with p_M = 0.6 (cone
  √(1 - 0.3) instead of √(1 - 0.25), 1.2 columns off at t = 40) they fail;
* three-leg under a zero-mean random overload (figure Cvectfig): C(x,t) is eq. C2vect on the
  lattice, exactly; with p_M = 0.4 the second peak moves from 2·0.949·t to 2·0.894·t and fails;
* random symmetric, noise over blocks of 4 rows, σ = 0.25: the lattice's second order passes,
  the bare response (second order set to zero) fails (measured: 8σ on R, 10σ on c_R);
* μ-model with open sides: the mean outflow is the averaged equation; scaled by 1.2 it fails.

Tolerances: the verdict's (Bonferroni at α = 1e-3 per comparison, grainstress/comparison.py).
"""
import numpy as np
import pytest

from grainstress import run as grainstress_run

from .helpers import assert_all_pass, run, scaled, verdicts, with_plan


@pytest.fixture(scope="module")
def three_leg():
    return run({"silo": {"width": 128, "height": 41},
                "model": {"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 0.5}},
                "ensemble": {"realisations": 640, "seed": 3},
                "observe": {"depths": [41], "response": {"depths": [21, 41], "source": 64}}, "run": {"backend": "numpy"}})


def test_three_leg_response_peaks_and_profile_pass(three_leg):
    assert_all_pass(three_leg, {"profile <w>(d)", "response R(x, d=21)", "response R(x, d=41)",
                                "response R_s(x, d=41)", "cone speed c_R(t)", "peak width, left peak",
                                "peak width, right peak"})


def test_three_leg_read_with_another_p_max_fails(three_leg):
    v = verdicts(with_plan(three_leg, p_value=0.6))
    assert v["response R(x, d=41)"] is False and v["cone speed c_R(t)"] is False


def test_three_leg_correlation_is_eq_C2vect_on_the_lattice():
    res = run({"silo": {"width": 256, "height": 41},
               "model": {"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 0.2}},
               "load": {"grain_weight": 0.0, "overload": {"kind": "random", "A0": 1.0}},
               "ensemble": {"realisations": 400, "seed": 3},
               "observe": {"depths": [21, 41], "correlation": {"max_lag": 100}, "profile": False},
               "run": {"backend": "numpy"}})
    assert_all_pass(res, {"correlation C(x, d=21)", "correlation C(x, d=41)"})
    assert verdicts(with_plan(res, p_value=0.4))["correlation C(x, d=41)"] is False


def test_random_symmetric_correlated_noise_is_the_lattice_second_order_not_the_bare_response(monkeypatch):
    res = run({"silo": {"width": 128, "height": 61},
               "model": {"kind": "random_symmetric", "c0": float(np.sqrt(0.6)), "sigma": 0.25,
                         "distribution": "uniform", "tan_psi": 1.0, "corr_rows": 4},
               "load": {"grain_weight": 0.0}, "ensemble": {"realisations": 1024, "seed": 7},
               "observe": {"response": {"depths": [61], "source": 64, "samples": 0}, "profile": False},
               "run": {"backend": "numpy"}})
    assert_all_pass(res, {"response R(x, d=61)", "cone speed c_R, d=61", "peak width, right peak, d=61"})
    from grainstress.theory import lattice_disorder as ld
    second_order = ld.random_symmetric_response

    def bare(*args, **kw):
        x, R0, R2 = second_order(*args, **kw)
        return x, R0, 0.0 * R2

    monkeypatch.setattr(ld, "random_symmetric_response", bare)
    v = verdicts(res)
    assert v["response R(x, d=61)"] is False and v["cone speed c_R, d=61"] is False


def test_mu_model_open_sides_outflow_is_the_averaged_equation():
    res = run({"silo": {"width": 128, "height": 41, "boundary": "open"},
               "model": {"kind": "mu_model", "c0": 0.6, "sigma": 0.2, "tan_psi": 1.0},
               "ensemble": {"realisations": 640, "seed": 7},
               "observe": {"response": {"depths": [41], "source": 64, "samples": 0}, "outflow": True},
               "run": {"backend": "numpy"}})
    assert_all_pass(res, {"outflow of F_t, left side", "outflow of F_t, right side", "profile <F_t>(d), open sides",
                          "response R(x, d=41)"})
    assert verdicts(scaled(res, "outflow", 1.2))["outflow of F_t, right side"] is False


def test_band_noise_is_the_lattice_second_order_with_its_modes(monkeypatch):
    """The built-in scene coeff1 (band-limited noise, 8 modes, 9-row blocks, antithetic pairs; issue 17 §2) at
    8192 realisations: the second order with the band's spectrum passes; without its second order (the bare
    response) or read as noise independent per column (same rms, every wavenumber) R(x, d=97) fails
    (measured max |pull| 0.98 against 5.4 and 8.0, the bound 4.32).  The pairs make the errors from the spread
    between realisations conservative for these linear statistics (their first orders cancel in a pair)."""
    from grainstress.scene import builtin_scene

    res = grainstress_run(builtin_scene("coeff1").replace(**{"ensemble.realisations": 8192}))
    assert_all_pass(res, {"response R(x, d=97)", "cone speed c_R, d=97", "peak width, right peak, d=97"})
    from grainstress.theory import lattice_disorder as ld
    second_order = ld.random_symmetric_response

    def bare(*args, modes=None, **kw):
        x, R0, R2 = second_order(*args, modes=modes, **kw)
        return x, R0, 0.0 * R2

    def white(*args, modes=None, **kw):
        return second_order(*args, modes=None, **kw)

    for wrong in (bare, white):
        monkeypatch.setattr(ld, "random_symmetric_response", wrong)
        assert verdicts(res)["response R(x, d=97)"] is False, wrong.__name__
