"""The verdict of a comparison (grainstress/comparison.py): Bonferroni over the points, Student t with the
error's degrees of freedom, allowances and rounding; ``check`` fails on any fail or when nothing was checked."""
import numpy as np
import pytest
from scipy import stats

from grainstress.compare import check
from grainstress.comparison import ALPHA, MIN_DOF, Comparison, threshold


def comp(sim, err, theory, **kw):
    x = np.arange(len(sim), dtype=float)
    return Comparison("c", "test", x, "x", np.asarray(sim, float), np.asarray(err, float),
                      np.asarray(theory, float), exact=True, **kw)


def test_threshold_is_the_two_sided_bonferroni_quantile():
    # n = 1: the plain two-sided 1e-3 quantile, 3.2905 (normal); n = 100: 1 - 1e-3/200 -> 4.4172
    assert threshold(1, None) == pytest.approx(3.2905, abs=1e-4)
    assert threshold(100, None) == pytest.approx(stats.norm.ppf(1 - ALPHA / 200), rel=1e-12)
    assert threshold(100, None) == pytest.approx(4.4172, abs=1e-4)
    assert threshold(10, 9) == pytest.approx(stats.t.ppf(1 - ALPHA / 20, 9), rel=1e-12)
    assert threshold(10, 9) > threshold(10, None)


def test_a_point_beyond_the_threshold_fails_and_one_inside_passes():
    z = threshold(3, 99)
    assert comp([0.0, 0.0, 0.99 * z], [1, 1, 1], [0, 0, 0], dof=99).verdict().passed is True
    assert comp([0.0, 0.0, 1.01 * z], [1, 1, 1], [0, 0, 0], dof=99).verdict().passed is False


def test_the_allowance_is_subtracted_before_the_error_bar():
    z = threshold(1, None)
    assert comp([z + 0.5], [1.0], [0.0], allow=0.6).verdict().passed is True
    assert comp([z + 0.5], [1.0], [0.0], allow=0.4).verdict().passed is False


def test_zero_error_bars_need_agreement_within_rounding():
    # a disorder-free run: the theory must hold to the rounding allowance, relative to max|theory|
    assert comp([1.0, 2.0 + 1e-12], [0, 0], [1.0, 2.0], rounding=1e-10).verdict().passed is True
    assert comp([1.0, 2.0 + 1e-6], [0, 0], [1.0, 2.0], rounding=1e-10).verdict().passed is False


def test_too_few_samples_behind_the_error_is_not_checked_and_check_needs_one_pass():
    few = comp([0.0], [1.0], [0.0], dof=MIN_DOF - 1)
    assert few.verdict().passed is None
    assert not check([few])                                 # nothing verified
    ok = comp([0.0], [1.0], [0.0], dof=100)
    bad = comp([100.0], [1.0], [0.0], dof=100)
    assert check([few, ok]) and not check([ok, bad])


def test_non_finite_simulation_fails_and_masked_points_do_not_count():
    assert comp([np.nan, 0.0], [1, 1], [0, 0], dof=50).verdict().passed is False
    assert comp([50.0, 0.0], [1, 1], [0, 0], dof=50, mask=np.array([False, True])).verdict().passed is True
