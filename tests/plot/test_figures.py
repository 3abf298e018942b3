"""grainstress.plot: each figure's artists carry the simulated values, their between-realisation
standard errors and the model's theory; no function changes the matplotlib backend.

Tolerances: the plotted numbers are the results' own float64 values (or a closed form evaluated
the same way), so they agree to rounding: rtol 1e-12.
"""
import matplotlib
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.container import ErrorbarContainer

import grainstress
import grainstress.plot as gp
from grainstress.observables.layout import response_x
from grainstress.theory import lattice_G0, pstar_pdf

OBS = {"depths": [8, 32], "histogram": {"bins": 24, "u_max": 6.0}, "profile": True,
       "response": {"depths": [8, 32], "samples": 0}, "correlation": {"max_lag": 6}}


def _scene(model=None, **over):
    d = {"name": "fig", "silo": {"width": 48, "height": 32}, "ensemble": {"realisations": 192, "seed": 5},
         "observe": OBS, "run": {"backend": "numpy"}, "model": model or {"q": {"family": "uniform"}}}
    d.update(over)
    return grainstress.Scene.from_dict(d)


@pytest.fixture(scope="module")
def uniform():
    return grainstress.run(_scene())


@pytest.fixture(scope="module")
def pile():
    H = 41
    return grainstress.run(_scene({"q": {"family": "fixed"}, "bias": {"V0": 0.4, "noise": 0.3}},
                                  silo={"width": 2 * H + 8, "height": H}, pile={"slope_deg": 45.0},
                                  observe={"depths": [20, H], "pressure": True, "profile": True}))


def _bars(ax):
    """(label, x, y, half-length of the y error bar) of every errorbar on ``ax``."""
    out = []
    for c in ax.containers:
        if isinstance(c, ErrorbarContainer):
            x, y = c.lines[0].get_data()
            seg = c.lines[2][0].get_segments() if c.lines[2] else []
            half = np.array([(s[1, 1] - s[0, 1]) / 2 for s in seg]) if len(seg) else None
            out.append((c.get_label(), np.asarray(x), np.asarray(y), half))
    return out


def _lines(ax, word):
    return [ln for ln in ax.get_lines() if word in str(ln.get_label())]


def test_histogram_error_bars_are_the_between_realisation_sem_and_the_gamma_law_is_drawn(uniform):
    ds = uniform.dataset
    ax = gp.histogram(uniform)
    assert isinstance(ax, Axes) and isinstance(ax.figure, matplotlib.figure.Figure)
    bars = _bars(ax)
    assert [b[0] for b in bars] == ["depth 8", "depth 32"]
    for (label, x, y, half), d in zip(bars, (8, 32)):
        keep = ds.hist_counts.sel(hist_depth=d).values > 0
        np.testing.assert_allclose(x, ds.w_bin.values[keep], rtol=1e-12)
        np.testing.assert_allclose(y, ds.hist_density.sel(hist_depth=d).values[keep], rtol=1e-12)
        np.testing.assert_allclose(half, ds.hist_density_sem.sel(hist_depth=d).values[keep], rtol=1e-12)
        assert (half > 0).all()
    (gamma,) = _lines(ax, "Gamma")
    u, p = gamma.get_data()
    np.testing.assert_allclose(p, pstar_pdf(u, 2), rtol=1e-12)
    assert ax.get_yscale() == "log"


def test_no_gamma_law_where_it_does_not_apply():
    res = grainstress.run(_scene({"q": {"family": "binary"}}, ensemble={"realisations": 64, "seed": 1}))
    ax = gp.histogram(res)
    assert _lines(ax, "Gamma") == [] and len(_bars(ax)) == 2


def test_one_granule_draws_no_error_bars_and_says_why():
    res = grainstress.run(_scene(ensemble={"realisations": 32, "seed": 1}))
    ax = gp.histogram(res)
    assert np.isnan(res.dataset.hist_density_sem.values).all()        # one granule: no spread to measure
    assert "need 2 granules" in ax.get_legend().get_title().get_text()


def test_response_error_bars_are_the_sem_and_G0_is_drawn_at_each_depth(uniform):
    ds = uniform.dataset
    ax = gp.response(uniform)
    bars = _bars(ax)
    assert len(bars) == 2
    for (label, x, y, half), d in zip(bars, (8, 32)):
        xs = response_x(uniform.plan, d)
        order = np.argsort(xs)
        g = ds.response_mean.sel(response_depth=d).values[order]
        s = ds.response_sem.sel(response_depth=d).values[order]
        reach = (np.abs(g) > 1e-12 * np.abs(g).max()) | (s > 1e-12 * np.abs(g).max())
        np.testing.assert_allclose(x, xs[order][reach], rtol=1e-12)
        np.testing.assert_allclose(y, g[reach], rtol=1e-12)
        np.testing.assert_allclose(half, s[reach], rtol=1e-12)
    theory = [ln for ln in ax.get_lines() if ln.get_gid() == "theory"]
    assert len(theory) == 2 and len(_lines(ax, "eq. Q2")) == 1           # one line per depth, named once
    for ln, d in zip(theory, (8, 32)):
        x, g = ln.get_data()
        np.testing.assert_allclose(g, lattice_G0(2, d - 1, x), rtol=1e-12, atol=1e-300)


def test_profile_band_is_the_spread_and_the_line_is_conservation(uniform):
    ds = uniform.dataset
    ax = gp.profile(uniform)
    (sim,) = _lines(ax, "simulation")
    np.testing.assert_allclose(sim.get_ydata(), ds.profile_mean.values, rtol=1e-12)
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    sd = np.sqrt(ds.profile_var.values)
    assert np.isclose(band.max(), (ds.profile_mean.values + sd).max(), rtol=1e-12)
    (cons,) = _lines(ax, "conservation")
    np.testing.assert_allclose(cons.get_ydata(), ds.depth.values * 1.0, rtol=1e-12)


def test_correlation_error_bars_propagate_both_sems(uniform):
    ds = uniform.dataset
    ax = gp.correlation(uniform)
    for (label, x, y, half), d in zip(_bars(ax), (8, 32)):
        w2 = float(d) ** 2                                           # <w>_d = d w_g exactly (periodic)
        m, sm = float(ds.corr_mean_mean.sel(corr_depth=d)), float(ds.corr_mean_sem.sel(corr_depth=d))
        want = np.sqrt(ds.corr_sem.sel(corr_depth=d).values ** 2 + (2 * m * sm) ** 2) / w2
        np.testing.assert_allclose(y, ds.correlation.sel(corr_depth=d).values / w2, rtol=1e-12)
        np.testing.assert_allclose(half, want, rtol=1e-12)


def test_pressure_error_bars_and_the_epe_profile(pile):
    ds = pile.dataset
    ax = gp.pressure(pile)
    bars = _bars(ax)
    assert [b[0] for b in bars] == ["depth 20", "depth 41"]
    for (label, x, y, half), d in zip(bars, (20, 41)):
        np.testing.assert_allclose(y, ds.pressure_mean.sel(pressure_depth=d).values, rtol=1e-12)
        np.testing.assert_allclose(half, ds.pressure_sem.sel(pressure_depth=d).values, rtol=1e-12)
    assert len(_lines(ax, "eq. epe")) == 1
    # the weight under the theory line is the pile's: rho0 c t² per a -> t²/2 grains (t = d - 1 rows)
    theory = [ln for ln in ax.get_lines() if ln.get_gid() == "theory"]
    assert len(theory) == 2
    x, w = theory[-1].get_data()
    assert abs(np.trapezoid(w, x) - 40 ** 2 / 2) < 1e-3 * 40 ** 2 / 2     # solve_epe conserves to rounding
    assert gp.default_what(pile) == "pressure"                          # a pile gets its pressure profile


def test_axes_passed_in_are_drawn_on(uniform):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    assert gp.histogram(uniform, ax=ax) is ax and len(_bars(ax)) == 2


def test_no_function_changes_the_backend(uniform, pile, tmp_path):
    import matplotlib.pyplot as plt

    before = matplotlib.get_backend()
    plt.switch_backend("svg")          # another non-interactive backend than the Agg that CI selects
    try:
        for f in (gp.histogram, gp.response, gp.profile, gp.correlation):
            f(uniform)
        gp.pressure(pile)
        gp.save(uniform, tmp_path / "a.png")
        gp.plot_histograms(uniform, tmp_path / "b.png")
        assert matplotlib.get_backend() == "svg"
    finally:
        plt.close("all")
        plt.switch_backend(before)
    assert (tmp_path / "a.png").stat().st_size > 10_000


def test_a_missing_observable_is_refused_with_the_key(pile, tmp_path):
    with pytest.raises(ValueError, match=r"no histogram \(set observe.histogram"):
        gp.save(pile, tmp_path / "x.png", "histogram")
    with pytest.raises(ValueError, match="observe.response"):
        gp.response(pile)
    assert gp.plot_histograms(pile, tmp_path / "y.png") is None


def test_a_file_without_the_granule_error_gets_no_error_bars(uniform):
    import copy

    old = copy.copy(uniform)
    old.state = {k: v for k, v in uniform.state.items() if k != "hist_frac"}
    ax = gp.histogram(old)
    assert all(b[3] is None for b in _bars(ax))
    assert "no error bars" in ax.get_legend().get_title().get_text()
