"""``grainstress report``: the figures' content (not pixels) shows what the paper says."""
import numpy as np
import pytest

from grainstress.report import build_report, cone_figures


class Built(dict):
    """The report's figures by name; a figure left out by ``--figures`` skips the tests that read it."""

    def __missing__(self, name):
        pytest.skip(f"figure {name} not built (--figures)")


def only_figures(config) -> list[str] | None:
    return [f for f in config.getoption("--figures").split(",") if f] or None


@pytest.fixture(scope="module")
def figs(tmp_path_factory, full, request):
    out = tmp_path_factory.mktemp("report")
    built = build_report(out, "full" if full else "ci", only=only_figures(request.config))   # --full: full size
    return Built({f.name: f for f in built}), out


def test_report_writes_every_figure_and_the_page(figs, request):
    if only_figures(request.config):
        pytest.skip("--figures: only some figures were built")
    figs, out = figs
    page = (out / "report.md").read_text()
    from grainstress.report import FIGURES
    for name in FIGURES:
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


# -- Gwdfig, Gsdfig, Cvectfig: the simulations (grainstress/report/disorder_figures.py).  Error bars:
# ``*_sem`` of numbers derived from the averaged response are the spread of 16 independent batches;
# per-site ``sim_sem``/``sim_C_sem_*`` are standard errors over all realisations.  A 4-sigma cut fails
# by chance with p ~ 6e-5 per number; the max-pull cuts over ~100-600 sites are set so that a chance
# failure has p < 1e-3 (4.5 sigma: 7e-6 per site; 5 sigma: 6e-7 per site).

def test_Gwdfig_simulated_peaks_sit_inside_the_cone_by_the_lattice_second_order_amount(figs):
    d = figs[0]["Gwdfig"].data
    c0, c, e = float(d["c0"]), float(d["sim_cR"]), float(d["sim_cR_sem"])
    assert abs(float(d["bare_cR"]) - c0) < 1e-9                      # the lattice centroid moves at c0 exactly
    assert c < c0 - 3 * e, (c, e)                                     # c_R < c0 (expected shift ~5 sigma at CI)
    assert abs(c - float(d["pt_cR"])) < 4 * e, (c, float(d["pt_cR"]), e)
    assert abs(float(d["sim_V"]) - float(d["pt_V"])) < 4 * float(d["sim_V_sem"])


def test_Gwdfig_simulated_response_is_the_lattice_second_order_response_site_by_site(figs):
    d = figs[0]["Gwdfig"].data
    x, t, sem = d["sim_x"], float(d["t"]), d["sim_sem"]
    on = (np.abs(x) <= t) & ((np.round(x) + t) % 2 == 0) & (sem > 0)
    assert on.sum() > 50
    pull = (d["sim_R"] - d["pt_R"])[on] / sem[on]
    assert np.abs(pull).max() < 4.5, np.abs(pull).max()
    bare = (d["sim_R"] - d["bare_R"])[on] / sem[on]
    assert np.abs(bare).max() > np.abs(pull).max()                  # the disorder shows, beyond the bare lattice


def test_Gwdfig_coeff1_overstates_the_lattice_renormalisation(figs):
    # the documented lattice/continuum discrepancy (NOTES reading 22): eq. coeff1 at the mapped disorder
    # predicts c_R = 0.734, the lattice 0.7741; eq. Gvw (+ the lattice's gamma0) a peak variance 25% wider
    d = figs[0]["Gwdfig"].data
    c, e, c0 = float(d["sim_cR"]), float(d["sim_cR_sem"]), float(d["c0"])
    assert c - float(d["paper_cR"]) > 50 * e
    assert (c0 - float(d["paper_cR"])) > 20 * (c0 - float(d["pt_cR"]))
    assert float(d["paper_V"]) - float(d["sim_V"]) > 10 * float(d["sim_V_sem"])


def test_Gwdfig_simulation_has_no_negative_dip_beside_the_peak(figs):
    # the paper's curve is negative beyond xi_- = 1.6 (theory test above); the lattice response is not,
    # there or anywhere in the cone, beyond its error bars (NOTES reading 22)
    d = figs[0]["Gwdfig"].data
    xi, Rs, sem = d["sim_xi_minus"], d["sim_R_scaled"], d["sim_R_scaled_sem"]
    dip = (xi > float(d["xi_dip_lo"])) & (xi < float(d["xi_dip_lo"]) + 1.0) & (sem > 0)
    assert dip.sum() >= 2
    assert (Rs[dip] / sem[dip]).min() > -3.0
    assert float(d["min_pull"]) > -4.5


def test_Gsdfig_simulated_peaks_move_inwards_but_stay_on_the_cone(figs):
    d = figs[0]["Gsdfig"].data
    c0 = float(d["c0"])
    for name in ("crit", "bound"):
        c, e = d[f"{name}_c"], d[f"{name}_c_sem"]
        assert np.all(c < c0 - 4 * e), (name, c, e)                 # separation shrinks vs the bare cone
        assert np.all(np.abs(c - d[f"{name}_pt_c"]) < 4 * e), (name, c, d[f"{name}_pt_c"], e)
        assert np.all(c > 0.95 * c0)                                 # ... but c_R = 0 is far: two peaks
    # more disorder, narrower cone (deepest depth, both error bars)
    e2 = np.hypot(d["crit_c_sem"][-1], d["bound_c_sem"][-1])
    assert d["bound_c"][-1] < d["crit_c"][-1] - 4 * e2
    assert np.all(d["pvs_c"] < 0.4 * c0)                           # eq. Pvs: X_+ far inside (theory)


def test_Gsdfig_simulated_peaks_move_as_t_and_spread_as_sqrt_t(figs):
    d = figs[0]["Gsdfig"].data
    for name in ("crit", "bound"):
        a, ea = float(d[f"{name}_x_exp"]), float(d[f"{name}_x_exp_sem"])
        assert abs(a - 1.0) < 4 * ea, (name, a, ea)                  # X_+ ∝ t: a cone, not t^(2/3)
        assert a - 2 / 3 > 20 * ea
        b, eb = float(d[f"{name}_w_exp"]), float(d[f"{name}_w_exp_sem"])
        assert abs(b - float(d[f"{name}_pt_w_exp"])) < 4 * eb, (name, b, eb)
        assert b < 2 / 3 - 4 * eb                                    # diffusive width, not t^(2/3)
    assert abs(float(d["pvs_x_exp"]) - 2 / 3) < 0.05                 # eq. Pvs with the same estimator


def test_Cvectfig_simulated_second_correlation_peak_at_2ct(figs):
    # tolerance: 2 columns, the spacing of the sub-lattice the rays live on (as
    # tests/validation/test_tensorial_correlation_peak.py); the exact lattice peak to a third of that
    d = figs[0]["Cvectfig"].data
    lag = d["sim_lag"]
    for dep in d["sim_depths"]:
        peak, two_ct = float(d[f"sim_peak_{dep}"]), float(d[f"two_ct_{dep}"])
        assert abs(peak - two_ct) <= 2.0, (dep, peak, two_ct)
        assert abs(peak - float(d[f"exact_peak_{dep}"])) < 0.7, (dep, peak, float(d[f"exact_peak_{dep}"]))
        C, sem = d[f"sim_C_{dep}"], d[f"sim_C_sem_{dep}"]
        i = int(np.argmin(np.abs(lag - peak)))
        assert C[i] > 10 * sem[i]                                    # a real peak, not noise
        between = (lag > 10) & (lag < peak - 10)
        assert C[i] > 5 * np.abs(C[between]).max()                   # nothing in between


def test_corr3D_peak_beyond_2ct_where_the_lattice_puts_it(figs):
    # the sub-ensembles' peak against the exact lattice's within 5 standard errors of their spread (plus
    # 1e-3 of rounding in the parabola); the peak beyond 2ct by the smoothed front 0.779 sqrt(2 gamma t),
    # to 0.15 spacing (3x the lattice corrections measured, tests/models/tensorial3d/test_corr3d_peak.py);
    # C(r) bin by bin within 5 error bars of the exact covariance, and a negative trough inside 2ct
    d = figs[0]["corr3D"].data
    r = d["sim_r"]
    for dep in d["sim_depths"]:
        sim, sem, lat = (float(d[f"{k}_{dep}"]) for k in ("sim_peak", "sim_peak_sem", "exact_peak"))
        assert abs(sim - lat) < 5 * sem + 1e-3, (dep, sim, lat, sem)
        two_ct, front = float(d[f"two_ct_{dep}"]), float(d[f"front_peak_{dep}"])
        assert lat > two_ct and abs(lat - front) < 0.15, (dep, lat, front, two_ct)
        C, Cs, ex = d[f"sim_C_{dep}"], d[f"sim_C_sem_{dep}"], d[f"exact_C_{dep}"]
        assert np.abs((C - ex) / Cs).max() < 5.0
        inside = (r > 0.5 * two_ct) & (r < two_ct - 1)
        assert C[inside].min() < -5 * Cs[inside][np.argmin(C[inside])]


def test_Cvectfig_simulated_correlation_is_the_exact_lattice_covariance(figs):
    d = figs[0]["Cvectfig"].data
    for dep in d["sim_depths"]:
        C, sem, ex = d[f"sim_C_{dep}"], d[f"sim_C_sem_{dep}"], d[f"exact_C_{dep}"]
        pull = (C - ex) / sem
        assert np.abs(pull).max() < 5.0, (dep, np.abs(pull).max())
        B = d[f"sim_B_{dep}"]
        assert abs(B[-1] - d[f"cohv_B_{dep}"][-1]) > 4 * sem[0]      # eq. Cohv misses the noise term's offset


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


def test_notension_rules_remove_negatives_reshape_P_and_keep_the_two_peaks(figs):
    """Figure notension (issue 17 §4; width 256, 128 realisations, depth 256 at CI size).  Measured over 4
    independent seeds of that size (mean ± sd): negative fraction 3.98 ± 0.02 % off, 0 with a rule (exact:
    by construction); var(u) 0.431 ± 0.004 off, 0.317 ± 0.002 open_legs, 0.997 ± 0.009 arch; P(u < 0.1)
    2.10 ± 0.17 %, 1.22 ± 0.07 %, 13.1 ± 0.1 %; β 1.83 ± 0.11, 1.78 ± 0.06, 1.13 ± 0.05; the response's
    maxima at |x| = 90-94 (sd 0.5-2.7) for c0·t = 90, heights 0.028-0.047 against |R(0)| <= 1e-3.  Every cut
    below lies at least 4 sd from the measured values."""
    d = figs[0]["notension"].data
    assert float(d["negative_off_256"]) > 0.02
    for rule in ("open_legs", "arch"):
        assert float(d[f"negative_{rule}_128"]) == 0.0 and float(d[f"negative_{rule}_256"]) == 0.0
    var = {r: float(d[f"var_{r}_256"]) for r in ("off", "open_legs", "arch")}
    small = {r: float(d[f"small_{r}_256"]) for r in ("off", "open_legs", "arch")}
    assert var["open_legs"] < 0.85 * var["off"] and var["arch"] > 2.0 * var["off"]
    assert small["open_legs"] < 0.8 * small["off"] and small["arch"] > 4.0 * small["off"]
    assert float(d["beta_arch"]) < min(1.4, float(d["beta_off"]) - 0.3)
    c0t = float(d["c0t"])
    for rule in ("off", "open_legs", "arch"):
        for side in ("m", "p"):
            assert 0.9 * c0t < abs(float(d[f"peak_{side}_{rule}"])) < 1.15 * c0t, (rule, side)
            height = float(d[f"peak_height_{side}_{rule}"])
            assert height > 0.015 and abs(float(d[f"centre_{rule}"])) < 0.25 * height


def test_coeff1_figure_simulation_follows_the_lattice_second_order(figs):
    """Figure coeff1 (issue 17 §2; 512 realisations per point at CI size, 16 sub-ensembles).  Each simulated
    cone shift lies within 4 standard errors (spread of the sub-ensembles) of the lattice's second order at
    the same depths, plus σ² of it for the next order in the noise (|v| up to 0.95; NOTES reading 35); the k → 0 second
    order lies below eq. coeff1 / 2π by its next order, 0.29 ε² (asserted: between 0.1 ε² and 0.5 ε²), and
    eq. coeff1 as printed is 2π times eq. coeff1 / 2π to second order in σ/σ_c."""
    d = figs[0]["coeff1"].data
    for M in (2, 4, 8):
        sim, sem, born = d[f"sim_M{M}"], d[f"sim_sem_M{M}"], d[f"born_t_M{M}"]
        sig = np.array(cone_figures.SIGMA[M])
        assert (np.abs(sim - born) <= 4 * sem + sig ** 2 * born).all(), (M, sim, sem, born)
        eps = d[f"eps_M{M}"][0]
        gap = 1.0 - d[f"born0_M{M}"] / d[f"coeff1_2pi_M{M}"]
        assert ((0.1 * eps ** 2 <= gap) & (gap <= 0.5 * eps ** 2)).all(), (M, gap, eps)
        np.testing.assert_allclose(d[f"coeff1_M{M}"] / d[f"coeff1_2pi_M{M}"], 2 * np.pi, rtol=0.05)
        # the simulated extra width of the right peak at both depths: the same second order, the same tolerance
        for i in (1, 2):
            w, ws, wb = d[f"width_sim_{i}_M{M}"], d[f"width_sim_sem_{i}_M{M}"], d[f"width_born_{i}_M{M}"]
            assert (np.abs(w - wb) <= 4 * ws + sig ** 2 * wb).all(), (M, i, w, ws, wb)
    # the width: the lattice's extra damping over eq. ctes2 / 2π is (L + 3)/(L - 1) within the next order in ε
    L = d["damping_L"]
    np.testing.assert_allclose(d["damping_ratio"], (L + 3) / (L - 1), rtol=0.5 * 0.114 ** 2)


def test_tail_figure_local_exponent_falls_with_depth_and_meets_the_mean_field_far_above_beta(figs, full):
    """Figure tail (issue 17 §3; N = 2, q_max = 0.8, present at every size; CI: 2^21 sites at each depth,
    16 independent groups).  The reasoning and tolerances of tests/validation/test_bounded_q_far_tail.py:
    t is the Bonferroni quantile of Student's t (15 dof) at α = 1e-3 over the windows shown; the mean field
    of eq. recu lies between β_∞ - t·err and the deepest histogram's β_loc + t·err; β_∞ equals it within
    t·err + NEXT_ORDER (0.04, the extrapolation's neglected 1/d term, from the 2^24-site run of
    benchmarks/RESULTS.md §4c, which measured it on the windows with S > 2e-3: at --full only those are
    held to it); where S > 1e-2 β_loc falls with depth by more than 3 combined errors and the deepest is
    more than 5 errors above the mean field; the mean field's own β_loc falls toward β from above and is
    still above 1.7 at S = 1e-9."""
    from scipy import stats

    from grainstress.theory import beta_tail
    from tests.validation.test_bounded_q_far_tail import NEXT_ORDER

    d = figs[0]["tail"].data
    k = "N2_q0.8"
    ok = d[f"inf_usable_{k}"]
    n = int(ok.sum())
    assert n >= 5, n
    t = stats.t.ppf(1 - 1e-3 / (2 * n), int(d[f"groups_{k}"]) - 1)
    beta, err, S = d[f"beta_loc_{k}"], d[f"beta_loc_err_{k}"], d[f"S_hi_{k}"][-1]
    inf, ierr, mf = d[f"beta_inf_{k}"], d[f"beta_inf_err_{k}"], d[f"mf_window_{k}"]
    assert np.all(inf[ok] - t * ierr[ok] < mf[ok]), np.c_[inf, ierr, mf][ok]
    assert np.all(mf[ok] < beta[-1][ok] + t * err[-1][ok]), np.c_[beta[-1], err[-1], mf][ok]
    near = ok & (S > 2e-3) if full else ok
    assert np.all(np.abs(inf - mf)[near] < t * ierr[near] + NEXT_ORDER), np.c_[inf, ierr, mf][near]
    big = ok & (S > 1e-2)
    assert big.sum() >= 3
    for j in range(beta.shape[0] - 1):                    # depths d/4 -> d/2 -> d
        diff = (beta[j] - beta[j + 1])[big]
        assert np.all(diff > 3 * np.hypot(err[j], err[j + 1])[big]), (j, diff)
    assert np.all((beta[-1] - mf)[big] > 5 * err[-1][big])
    b0 = float(d[f"beta_{k}"])
    assert b0 == pytest.approx(beta_tail(2, 0.8)) == pytest.approx(1.4748, abs=1e-4)
    Sm, bm = d[f"mf_S_{k}"], d[f"mf_beta_loc_{k}"]
    sel = (Sm < 1e-2) & (Sm > 1e-30)
    assert np.all(np.diff(bm[sel]) < 0) and np.all(bm[sel] > b0)
    assert np.interp(9.0, -np.log10(Sm), bm) > 1.7
