"""``grainstress report``: the figures' content (not pixels) shows what the paper says."""
import numpy as np
import pytest

from grainstress.report import build_report


@pytest.fixture(scope="module")
def figs(tmp_path_factory, full):
    out = tmp_path_factory.mktemp("report")
    return {f.name: f for f in build_report(out, "full" if full else "ci")}, out   # --full: the full-size figures


def test_report_writes_every_figure_and_the_page(figs):
    figs, out = figs
    page = (out / "report.md").read_text()
    for name in ("repscalar", "CFCfig", "CSCfig", "pep", "Gwdfig", "Gsdfig", "Cvectfig", "green", "histo3leg"):
        assert f"## {name}" in page
    for f in figs.values():
        assert f.path.stat().st_size > 5000


def test_repscalar_single_response_positive_and_average_is_G0(figs):
    d = figs[0]["repscalar"].data
    assert d["single"].min() >= 0.0                         # scalar model: G >= 0 in every realisation
    assert np.abs(d["average"] - d["G0"]).max() < 0.1 * d["G0"].max()
    assert np.abs(d["single"] - d["G0"]).max() > 0.3 * d["G0"].max()   # not self-averaging


def test_Gwdfig_goes_negative_near_xi_minus_2(figs):
    d = figs[0]["Gwdfig"].data
    xi, R = d["xi_minus"], d["R_scaled"]
    near2 = (xi > 1.6) & (xi < 2.4)
    assert R[near2].min() < 0.0
    assert R[np.argmin(np.abs(xi))] > 0.0                     # positive at the peak


def test_Gsdfig_peaks_move_as_t_to_the_two_thirds(figs):
    # at c_R = 0 the ballistic peaks are gone: in xi = x/(lambda t^(2/3)) the maximum stays put
    # (measured: xi = -1.99, -2.09, -2.16 at t = 100, 400, 1600), i.e. x_peak ∝ t^(2/3), not t
    d = figs[0]["Gsdfig"].data
    peaks = [abs(d[f"xi_{t}"][np.argmax(d[f"R_{t}"])]) for t in ("100", "400", "1600")]
    assert max(peaks) / min(peaks) < 1.15
    assert all(1.5 < p < 2.5 for p in peaks)


def test_Cvectfig_second_correlation_peak_at_2_cR_t(figs):
    d = figs[0]["Cvectfig"].data
    x, B = d["x"], d["B"]
    far = x > 0.5 * float(d["two_cR_t"])
    xm = x[far][np.argmin(B[far])]                           # a dip of B is a peak of C
    assert abs(xm - float(d["two_cR_t"])) < 0.05 * float(d["two_cR_t"])


def test_pep_dip_inverse_V0_squared_and_depth_independence(figs):
    d = figs[0]["pep"].data
    slope = np.polyfit(np.log(d["V0"][:3]), np.log(d["w0_vs_V0"][:3]), 1)[0]
    assert abs(slope + 2.0) < 0.25                           # w(0,t) ∝ 1/V0² at small V0
    wt = d["w0_vs_t"][1:]
    assert np.ptp(wt) / wt.mean() < 0.05                     # independent of t
    eps = d["eps"]
    mid = np.argmin(np.abs(d["x_over_t"]))
    assert eps[mid] < eps.max() / 10                         # the dip under the apex


@pytest.mark.parametrize("name", ["CFCfig", "CSCfig"])
def test_scalar_correlation_is_structureless(figs, name):
    d = figs[0][name].data
    for key in [k for k in d if k.startswith("B_")]:
        B = d[key][1:]
        rel = B / B[-1]
        assert np.all(np.abs(rel[-20:] - 1.0) < 0.1)          # a plateau, no second peak


def test_green_response_goes_negative_and_peaks_sit_inside_the_cone(figs):
    d = figs[0]["green"].data
    assert d["single"].min() < 0.0                                  # unaveraged: negative somewhere
    pulls = d["average"] / np.where(d["sem"] > 0, d["sem"], np.inf)
    assert pulls.min() < -4.0                                       # averaged: negative at > 4 sigma
    assert float(d["cone_speed"]) < 0.6 - 4 * float(d["cone_speed_sem"])   # c_R < c0


def test_histo3leg_maximal_disorder_has_the_broader_tail(figs):
    d = figs[0]["histo3leg"].data
    u = d["u_pM1_H256"]
    at = np.argmin(np.abs(u - 2.45))
    assert d["P_pM1_H256"][at] > 20 * max(d["P_pM0.5_H256"][at], 1e-12)   # p_M = 1 tail is much heavier
    assert float(d["negative_pM1_H256"]) > 0.005                   # negative forces exist (sec. 5.2)
    assert float(d["negative_pM0.5_H256"]) < float(d["negative_pM1_H256"])
