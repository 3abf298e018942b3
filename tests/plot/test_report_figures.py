"""The report figures ``histo3leg`` and ``pep`` (CI size): error bars, theory lines, a legend on
every panel, and no matplotlib backend selected.

Tolerances: plotted numbers are the figure's own float64 data, so they agree to rounding (rtol 1e-12).
"""
import matplotlib
import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer

from grainstress.observables.tail import tail_log_sf
from grainstress.report import build_report


@pytest.fixture(scope="module")
def figs(tmp_path_factory):
    import matplotlib.pyplot as plt

    before = matplotlib.get_backend()
    plt.switch_backend("svg")            # not the Agg that CI selects: a matplotlib.use("Agg") would show
    try:
        out = {f.name: f for f in build_report(tmp_path_factory.mktemp("report"), "ci", ["histo3leg", "pep"])}
        assert matplotlib.get_backend() == "svg"
    finally:
        plt.switch_backend(before)
    return out


def _half_bars(c: ErrorbarContainer) -> np.ndarray:
    return np.array([(s[1, 1] - s[0, 1]) / 2 for s in c.lines[2][0].get_segments()])


def test_histo3leg_has_between_realisation_error_bars_and_tail_fits(figs):
    f = figs["histo3leg"]
    (ax,) = f.figure.axes
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    keys = ["pM1_H256", "pM1_H512", "pM0.5_H256"]
    assert len(bars) == 3
    for c, key in zip(bars, keys):
        P, sem = f.data[f"P_{key}"], f.data[f"P_sem_{key}"]
        keep = P > 0
        np.testing.assert_allclose(c.lines[0].get_ydata(), P[keep], rtol=1e-12)
        np.testing.assert_allclose(_half_bars(c), sem[keep], rtol=1e-12)
        assert np.isfinite(sem[keep]).all() and (sem[keep] > 0).any()      # 4 granules: a spread exists
    fits = [ln for ln in ax.get_lines() if "β =" in str(ln.get_label())]
    assert len(fits) == 3
    for ln, key in zip(fits, keys):
        beta = float(f.data[f"beta_{key}"])
        assert f"β = {beta:.2f}" in ln.get_label() and f"{beta:.2f}" in f.caption
        u, p = ln.get_data()
        # the fitted curve is exp(-(u/s)^β) up to a constant: its log is linear in u^β
        slope = np.polyfit(u ** beta, np.log(p), 1)
        np.testing.assert_allclose(np.polyval(slope, u ** beta), np.log(p), rtol=1e-9, atol=1e-9)


def test_histo3leg_tail_fit_is_normalised_to_the_tail_mass(figs):
    d = figs["histo3leg"].data
    for key in ("pM1_H256", "pM0.5_H256"):
        u, p, P = d[f"fit_u_{key}"], d[f"fit_P_{key}"], d[f"P_{key}"]
        beta, s = float(d[f"beta_{key}"]), float(d[f"fit_scale_{key}"])
        du = float(d[f"u_{key}"][1] - d[f"u_{key}"][0])
        # the law's mass beyond the last bin edge, analytically: p(u) ∝ exp(-(u/s)^β)
        beyond = p[-1] * np.exp((u[-1] / s) ** beta + tail_log_sf(u[-1], beta, s))
        mass_fit = np.trapezoid(p, u) + beyond
        mass_sim = P[d[f"u_{key}"] > u[0]].sum() * du
        # equal but for the over-flow sites (u >= 6, a few in 1e5) and the trapezoid rule on 200 points
        # (relative 1e-4): 1 %
        assert abs(mass_fit - mass_sim) < 0.01 * mass_sim, (mass_fit, mass_sim)


def test_pep_every_panel_has_a_legend_and_plain_log_ticks(figs):
    f = figs["pep"]
    axes = f.figure.axes
    assert len(axes) == 3
    for ax in axes:
        leg = ax.get_legend()
        assert leg is not None and len(leg.get_texts()) >= 1
    labels = [t.get_text() for t in axes[1].get_xticklabels()]
    assert labels == ["0.1", "0.15", "0.2", "0.3", "0.4"]
    bars = [c for c in axes[0].containers if isinstance(c, ErrorbarContainer)]
    assert len(bars) == 1 and (_half_bars(bars[0]) > 0).any()     # the lattice pile's s.e. between realisations
