"""The band-limited noise (law ``band``, issue 17 part 2) and the renormalised cone of eq. ``coeff1``.

The field is v(x) = σ√(2/M) Σ_{n=1..M} cos 2π(n x/W + u_n) with M phases per block of rows
(:func:`grainstress.models.tensorial.formulae.noise.noise_band`).  Exact invariants, to rounding: every
realisation's row has spatial mean 0 and spatial mean square σ² (the modes are orthogonal on the periodic
row), its power lies on the wavenumbers n = 1..M only, |v| ≤ σ√(2M), rows of one block share it, and an
antithetic pair sees v and -v.  The theory: the lattice's second-order cone speed tends to eq. ``coeff1``
at the mapped disorder divided by 2π as ε = cΛℓ_t → 0, the difference being the next order in ε (measured
0.29 ε²; bound asserted: ε²/2).  The simulation: the half-centroid speed's shift matches the lattice's
second order at the same depths within 4 standard errors of the spread of 16 sub-ensembles plus σ² of it
(the next order in the noise), and is at least 10 standard errors from eq. ``coeff1`` as printed.
"""
from __future__ import annotations

import numpy as np
import pytest

from grainstress.models.registry import plan_from_scene
from grainstress.models.tensorial.numpy import TKernel
from grainstress.scene import builtin_scene
from grainstress.scene.errors import SceneError
from grainstress.theory import lattice_disorder as lt
from grainstress.theory.tensorial import renormalised
from tests.hostile.helpers import cli, output_of

BASE = builtin_scene("coeff1")


def noise(scene, rs, t):
    """v of the parents of row t, (B, W): η = c0²(1 + v)."""
    k = TKernel(plan_from_scene(scene))
    eta = k.coefficients(np.asarray(rs), t).eta
    return eta / scene.model.c0 ** 2 - 1.0


@pytest.mark.parametrize("precision, tol", [("float64", 1e-13), ("float32", 2e-6)])
def test_band_field_invariants(precision, tol):
    s = BASE.replace(**{"run.precision": precision})
    M, sig, W = s.model.modes, s.model.sigma, s.silo.width
    v = noise(s, np.arange(64), 0).astype(np.float64)
    assert np.abs(v.mean(axis=1)).max() < tol                          # no q = 0 mode
    np.testing.assert_allclose((v * v).mean(axis=1), sig * sig, rtol=20 * tol)
    power = np.abs(np.fft.rfft(v, axis=1)) ** 2 / W ** 2
    assert power[:, M + 1:].max() < (tol * sig) ** 2 * W               # nothing beyond the band
    assert (power[:, 1:M + 1].sum(axis=1) > 0.49 * sig * sig).all()     # σ²/2 per side of the band
    assert np.abs(v).max() <= sig * np.sqrt(2 * M)
    # a block of corr_rows rows shares its field; the next block draws another
    L = s.model.corr_rows
    np.testing.assert_array_equal(noise(s, np.arange(8), L - 1), noise(s, np.arange(8), 0))
    assert np.abs(noise(s, np.arange(8), L) - noise(s, np.arange(8), 0)).max() > 0.1 * sig


def test_antithetic_pairs_see_opposite_noise_and_plain_draws_do_not():
    v = noise(BASE, np.arange(32), 0)
    np.testing.assert_allclose(v[1::2], -v[0::2], atol=1e-12)
    # the even member is the pair's own draw: realisation 2k of the antithetic run is pair k's phases
    plain = noise(BASE.replace(**{"model.antithetic": False}), np.arange(16), 0)
    np.testing.assert_array_equal(v[0::2], plain)


def test_band_noise_conserves_the_weight_row_by_row():
    s = BASE.replace(**{"load.grain_weight": 1.0, "observe.profile": True, "ensemble.realisations": 64,
                        "silo.height": 40, "observe.response.depths": [20, 40]})
    import grainstress
    res = grainstress.run(s)
    np.testing.assert_allclose(res.dataset.profile_mean.values, res.plan.nominal_means, rtol=1e-12)


@pytest.mark.parametrize("change, key", [
    ({"model.modes": None}, "model.modes"),
    ({"model.modes": 64}, "model.modes"),
    ({"model.corr_columns": 2}, "model.corr_columns"),
    ({"model.distribution": "uniform"}, "model.modes"),
    ({"model.distribution": "uniform", "model.modes": None}, "model.antithetic"),
    ({"model.sigma": 0.36}, "model: unstable"),            # |v| <= σ√16 = 1.44: η < 0 somewhere
])
def test_band_scene_refusals_name_the_key(change, key):
    with pytest.raises(SceneError) as err:
        BASE.replace(**change)
    assert key in str(err.value)


def test_cli_runs_a_band_scene_on_taichi(tmp_path):
    # NumPy, Warp and Taichi run the band law (against NumPy: test_band_noise_warp.py, test_band_noise_taichi.py):
    # the CLI runs the built-in coeff1 (64 realisations) with backend = "taichi"
    pytest.importorskip("taichi")
    import grainstress
    from grainstress.scene import builtin_scene_text
    f = tmp_path / "s.toml"
    f.write_text(builtin_scene_text("coeff1").replace('backend = "auto"', 'backend = "taichi"')
                 .replace("realisations = 2048", "realisations = 64"))
    r = cli("run", f, "-o", tmp_path / "o.h5", "-q")
    assert r.exit_code == 0, output_of(r)
    ds = grainstress.open(tmp_path / "o.h5").dataset
    assert (ds.attrs["backend"], ds.attrs["device"]) == ("taichi", "cpu")
    assert np.isfinite(ds["response_mean"].values).all()


def test_coeff1_on_lattice_is_the_papers_formula_for_independent_columns():
    s = lt.lattice_sigma(0.32, 0.6, 4)
    th = lt.coeff1_on_lattice(0.6, s, 4)
    ref = renormalised(0.6, *lt.paper_disorder(s, 4))
    np.testing.assert_allclose([th["c_R"], th["gamma"], th["sigma_over_sigma_c"]], [ref.c_R, ref.gamma, 0.32],
                               rtol=1e-12)


@pytest.mark.parametrize("W", [512, 2048, 8192])
def test_lattice_second_order_tends_to_coeff1_over_two_pi(W):
    th = lt.coeff1_on_lattice(0.6, 0.3, 9, 2.0, W, 4)
    c, eps = th["c"], th["eps"]
    ratio = (c * c - th["c_R"] ** 2) / (c * c - lt.born_cone_speed(0.6, 0.3, 9, 2.0, W, 4) ** 2)
    # the next order of H(q, τ) = sin(cqτ)/(cq) = τ(1 - (cqτ)²/6 + ...) over the band and the block
    assert abs(ratio / (2 * np.pi) - 1.0) <= 0.5 * eps * eps, (ratio, eps)


def test_simulated_cone_shift_is_the_lattice_second_order_not_coeff1_as_printed():
    from grainstress.report.cone_figures import SIGMA, point
    p = point(BASE.replace(**{"ensemble.realisations": 2048}), 8, SIGMA[8][-1])
    # the next order in the noise is relative O(σ²) (|v| reaches 0.94; measured at 65536 realisations: the
    # simulated shift is 0.96 ± 0.03 of the second order at this σ = 0.235, 0.82 ± 0.08 at M = 4, σ = 0.335)
    allow = 4 * p["sim_sem"] + p["born_t"] * SIGMA[8][-1] ** 2
    assert abs(p["sim"] - p["born_t"]) <= allow, p
    assert p["coeff1"] - p["sim"] >= 10 * p["sim_sem"], p
    # the extra width of the right peak (variance less the bare lattice's, column²) at both depths: the same
    # second order, within 4 errors of the 16 sub-ensembles plus its relative next order σ²
    for i in (1, 2):
        allow = 4 * p[f"width_sim_sem_{i}"] + p[f"width_born_{i}"] * SIGMA[8][-1] ** 2
        assert abs(p[f"width_sim_{i}"] - p[f"width_born_{i}"]) <= allow, p


@pytest.mark.parametrize("L", [9, 17, 33])
def test_lattice_second_order_damping_is_ctes2_over_two_pi_with_the_lattice_moment(L):
    """At one small k (k/Λ = 1/32, ε = 0.114) the secular fit of the Born term gives the cone shift of
    :func:`born_cone_speed` (two computations of one quantity) and an extra damping that is eq. ``ctes2``/2π
    with the mapping's moment Σ w s² of the pairs (s = rows between them, w = (L-1-s)/L) replaced by
    Σ w s(s+2): the ratio n(n-1)(n+4)/12 over n²(n-1)/12 = (L + 3)/(L - 1), n = L - 1.  Tolerance: the
    next order, ε²/2 (as above; measured 0.0028 and 0.001)."""
    c0sq, sig, tp, M, eps = 0.6, 0.3, 2.0, 32, 0.114
    c = np.sqrt(c0sq) / tp
    W = int(round(2 * np.pi * M * c * 0.75 * (L - 1) / eps))
    dc, gamma = lt.born_small_k(c0sq, sig, L, tp, W, M)
    th = lt.coeff1_on_lattice(c0sq, sig, L, tp, W, M)
    assert abs(dc / (1.0 - lt.born_cone_speed(c0sq, sig, L, tp, W, M) / c) - 1.0) <= 0.5 * eps ** 2
    ratio = gamma / (th["gamma"] / (2 * np.pi))
    assert abs(ratio / ((L + 3) / (L - 1)) - 1.0) <= 0.5 * eps ** 2, ratio


def test_cone_width_benchmark_follows_the_second_order(full):
    """``python -m benchmarks.cone_width --size ci`` (W = 256, M = 8, 1024 realisations, NumPy; ``--full``: the
    ``gpu`` size, W = 2048, M = 64, depths to 1281, 65536 realisations, Warp CUDA float32): the simulated
    extra width ΔV at each depth is the lattice second order within 4 errors of the 16 sub-ensembles plus
    its relative next order σ²; and the second order's own slope between t = 96 and 160 rows is already the
    k ≪ Λ damping 2·D_R of :func:`born_small_k` within 10 % (the peaks are 9-12 columns wide against
    1/Λ = 5: measured 6 %), which is eq. ctes2/2π × (L + 3)/(L - 1) within the next order in ε (ε²/2)."""
    from benchmarks.cone_width import SIZES, markdown, measure
    from grainstress.backends.select import cuda_present

    if full and not cuda_present():
        pytest.skip("--full: the gpu size needs CUDA (1.7e11 site-updates)")
    size = SIZES["gpu" if full else "ci"]
    r = measure(size)
    print(markdown(r))          # the table of RESULTS.md (pytest -s)
    sg = size["sigma"]
    for w in r["rows"]:
        assert abs(w["sim"] - w["born"]) <= 4 * w["sem"] + sg ** 2 * w["born"], w
    assert abs(r["slope_born"] / r["two_D_R_lattice"] - 1.0) <= 0.10, r
    L, eps = 9, r["eps"]
    assert abs(r["two_D_R_lattice"] / r["two_D_R_ctes2_2pi"] / ((L + 3) / (L - 1)) - 1.0) <= 0.5 * eps ** 2, r
