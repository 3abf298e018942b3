"""The Warp backend of the tensorial models reproduces the NumPy reference, observable by observable.

Each case runs one small scene on ``numpy`` and on ``warp`` (CPU here; the GPU
session reruns this file with GRAINSTRESS_WARP_TEST_DEVICE=cuda) and compares
``res.dataset`` with :func:`grainstress.testing.equivalence.assert_equivalent`.
Covered: three-leg with fixed p and with p uniform in [0, p_M] (p_M = 1 too);
de Gennes with constant, gaussian (clipped), uniform and angle-recipe
coefficients, correlation lengths ℓ_x, ℓ_t > 1 (ℓ_x not dividing the width),
shared noises and the side texture μ·sign(x) (FPA) under a sandpile with its
pressure profile; the RW, μ-model and double-scalar presets; periodic and open
sides; the point response (R and R_s, peaks, samples); random, uniform and point
overloads; float32 and float64; the three schemes (``reg``: a thread per
realisation with the row in registers, what narrow silos run by default;
``sweep``: the same with the row in memory, forced with
``TKernel.use_registers = False``; ``rows``: a thread per strip of columns, forced on narrow silos
with 4- or 8-column strips and short row chunks so that halos, wrapped halos
and chunk boundaries all occur), each in the CPU state layout and, forced with
``TKernel.coalesced`` (``gpu_layout``), in the CUDA one; ensembles that
batches do not divide.  ``reg`` and ``sweep`` give the same bits (the same
arithmetic in the same order, the same Philox calls): checked with rtol = atol = 0
on several scenes, over chunk boundaries.  Cases
are grouped so that each compiles one Warp module (seconds on a CPU).

Tolerances (|warp - numpy| <= atol + rtol·|numpy|, element-wise):

* float64, and float32 scenes whose coefficients need no transcendental
  function (constants, side texture, the uniform law, the three-leg p, the
  overloads): the state is the same IEEE arithmetic in the same order (FMA
  contraction off, a child summed body + T(+1) + T(0) + T(-1) as
  :func:`grainstress.models.tensorial.formulae.emission.child`), so only the order of the float64
  statistics sums differs (pairwise in NumPy, sequential and shifted here):
  ``rtol = 1e-12`` (>= n·eps for the n <= 32·40 terms of a granule sum).  A
  result that is a cancellation of terms of size S gets ``atol = rtol·S`` for
  means and sems (rtol·S² for variances, rtol·S²·n for M2), with S the natural
  scale of the observable: max |<σzz>| for the profiles, outflows, pressure and
  fields; 1 for u, v and the responses; W/2 for centroids and peak positions,
  (W/2)² for the peak variances, W/2 for the derived peak widths and
  2W for the cone speed tan ψ·<X_+ - X_->/(2t) (tan ψ <= 1.5 here).
  Histogram counts and σxz fractions are then exact.
* float32 with the gaussian (log, sqrt, cos) or angle (tan) law: NumPy's SIMD
  float32 transcendentals and the C library's (or CUDA's) differ by a few ulp,
  so a coefficient differs by δ <= 8u (u = 2^-24).  A parent's legs then move by
  <= δ·|(τ/a)·flux| and the scheme does not amplify (|λ| <= 1, design note
  "Stability"), so after H rows the error relative to the row's force scale
  is <= 2·δ·(1 + τ/a·c_max)·H; with τ/a·c_max <= 3 in these scenes and twice that
  for quadratic observables: ``rtol = 64·H·u`` (4.6e-5 for H = 12), with the
  same absolute floors.  A count can then change only for a site within that
  distance of a bin edge: at most 2 samples may move to a neighbouring bin, and
  a σxz fraction by at most 2/W.
"""
import math
import os

import numpy as np
import pytest

warp = pytest.importorskip("warp")

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")

import grainstress  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.models.tensorial.warp import kernel as wt  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402
from grainstress.testing.equivalence import assert_equivalent  # noqa: E402

from tests.helpers.equivalence import histogram_counts_match, moment_floors  # noqa: E402  (same directory)

U32 = 2.0 ** -24
COUNTS = ("hist_counts", "hist_under", "hist_over", "hist_density")
FRACTIONS = ("hist_sxz", )


def scene(model, width, height, boundary="periodic", precision="float64", realisations=70, batch=64,
          overload=None, depths=None, response=True, corr=True, fields=False, pile=None, pressure=False,
          grain_weight=1.0, profile=True):
    depths = depths or sorted({1, height // 2, height})
    observe = {"depths": depths, "histogram": {"bins": 12, "u_max": 3.0}, "profile": profile,
               "outflow": boundary == "open", "fields": fields, "pressure": pressure}
    if response:
        observe["response"] = {"depths": depths, "samples": 3}
    if corr:
        observe["correlation"] = {"max_lag": min(4, width // 2)}
    d = {"silo": {"width": width, "height": height, "boundary": boundary}, "model": model,
         "load": {"grain_weight": grain_weight, "overload": overload or {"kind": "none"}},
         "ensemble": {"realisations": realisations, "seed": 7, "batch": batch},
         "observe": observe, "run": {"backend": "numpy", "precision": precision}}
    if pile:
        d["pile"] = pile
    return grainstress.Scene.from_dict(d)


def tolerances(ref, width: int, rtol: float) -> dict:
    """atol per variable: rtol times the natural scale of each observable (see the module doc)."""
    prof = float(np.nanmax(np.abs(ref["profile_mean"].values))) if "profile_mean" in ref else 1.0
    c0 = float(np.nanmax(np.abs(ref["corr_mean"].values[:, 0]))) if "corr_mean" in ref else 1.0
    half = width / 2
    scale = {"profile": prof, "profile_shear": prof, "outflow": prof, "outflow_shear": prof, "pressure": prof,
             "hist_u": 1.0, "hist_sxz_u": 1.0, "hist_sxz": 1.0, "response": 1.0, "response_shear": 1.0,
             "peak_mass": 1.0, "centroid": half, "centroid2": half ** 2, "peak_x": half, "peak_sep": width,
             "peak_var": half ** 2, "corr": c0, "corr_mean": math.sqrt(c0)}
    derived = {"cone_speed": 2.0 * width, "peak_width": half}
    atol = {"correlation": rtol * c0, "response_samples": rtol, "field_w": rtol * prof, "field_g": rtol,
            "hist_sxz_density": rtol * 12 / 6.0}
    for key, s in scale.items():
        if f"{key}_mean" in ref:
            atol.update(moment_floors(ref, key, rtol, s))
    for key, s in derived.items():
        atol.update({key: rtol * s, f"{key}_sem": rtol * s})
    return atol


def use_scheme(monkeypatch, scheme=None, strip=4, chunk=None, gpu_layout=False):
    """Force a scheme (None: what the width picks; "reg": the register scheme, forced with
    GRAINSTRESS_WARP_SCHEME beyond its automatic bound; "sweep": ``use_registers = False``; "rows": strips
    of ``strip`` columns), ``chunk`` rows per chunk and (``gpu_layout``) the CUDA state layouts on the CPU."""
    monkeypatch.delenv("GRAINSTRESS_WARP_SCHEME", raising=False)
    if scheme == "reg":
        monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", "reg")
    monkeypatch.setattr(wt.TKernel, "use_registers", scheme != "sweep")
    monkeypatch.setattr(wt.TKernel, "coalesced", True if gpu_layout else None)
    if scheme == "rows":
        monkeypatch.setattr(wt.TKernel, "sweep_max_width", 0)
        monkeypatch.setattr(wt.TKernel, "rows_strip", strip)
    if chunk:
        monkeypatch.setattr(wt.TKernel, "max_rows_per_chunk", chunk)


def run_warp(sc):
    out = grainstress.run(sc.replace(**{"run.backend": "warp", "run.device": DEVICE})).dataset
    assert (out.attrs["backend"], out.attrs["device"]) == ("warp", DEVICE)
    return out


def run_both(sc, monkeypatch, scheme=None, strip=4, chunk=None, gpu_layout=False):
    """Run ``sc`` on both backends (warp with ``use_scheme``'s settings); ``scheme="reg"`` also checks that
    the register scheme is the one that ran."""
    use_scheme(monkeypatch, scheme, strip, chunk, gpu_layout)
    if scheme == "reg":
        assert warp_kernel(sc).spec.scheme == "reg"
    ref = grainstress.run(sc).dataset
    out = run_warp(sc)
    assert ref.attrs["backend"] == "numpy"
    return ref, out


def reg_equals_sweep(sc, monkeypatch, chunk=None, gpu_layout=False):
    """The register scheme gives the sweep's bits, and makes the same Philox calls."""
    use_scheme(monkeypatch, "reg", chunk=chunk, gpu_layout=gpu_layout)
    k = warp_kernel(sc)
    assert k.spec.scheme == "reg"
    reg = run_warp(sc)
    calls = k.run_batch(0, 5).rng_calls
    use_scheme(monkeypatch, "sweep", chunk=chunk, gpu_layout=gpu_layout)
    k = warp_kernel(sc)
    assert k.spec.scheme == "sweep"
    sweep = run_warp(sc)
    assert_equivalent(reg, sweep, rtol=0.0, atol=0.0)
    assert k.run_batch(0, 5).rng_calls == calls


def check(ref, out, width, rtol, moved=0):
    """assert_equivalent with the floors above; counts exact or within ``moved`` samples, fractions within 2/W."""
    assert sorted(ref.data_vars) == sorted(out.data_vars)
    if "hist_counts" in ref:
        histogram_counts_match(ref, out, moved)
        keep = [v for v in COUNTS if v in ref]
        if moved:
            frac = [v for v in ref.data_vars if v.startswith("hist_sxz") and not v.startswith("hist_sxz_u")]
            for v in frac:
                if v.endswith("_n"):
                    assert (ref[v].values == out[v].values).all()
                    continue
                tol = 2.0 / width * (float(ref["hist_sxz_n"].max()) if v.endswith("_m2") else 1.0)
                if v.startswith("hist_sxz_density"):
                    tol *= 12 / 6.0          # density = fraction / bin width (2 u_max / bins)
                assert np.nanmax(np.abs(ref[v].values - out[v].values)) <= tol, v
            keep += frac
        ref, out = ref.drop_vars(keep), out.drop_vars(keep)
    assert_equivalent(ref, out, rtol=rtol, atol=0.0, atol_by_var=tolerances(ref, width, rtol))


def rtol_f32(height: int) -> float:
    return 64 * height * U32


def warp_kernel(sc):
    wsc = sc.replace(**{"run.backend": "warp", "run.device": DEVICE})
    return make_kernel(wsc, plan_from_scene(wsc))


RW = {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.25, "tan_psi": 1.2}
DG_ALL = {"kind": "de_gennes", "tan_psi": 1.5, "corr_rows": 3, "corr_columns": 2,
          "eta": {"kind": "random", "mean": 0.6, "sigma": 0.3, "distribution": "gaussian", "clip": 2.0},
          "eta_prime": {"kind": "random", "mean": 1.0, "sigma": 0.2},
          "mu": {"kind": "side", "value": 0.2},
          "mu_prime": {"kind": "random", "mean": 0.0, "scale": 0.3, "sigma": 0.5}}


# -- float64 ----------------------------------------------------------------------------------------

def test_f64_three_leg_fixed_p_periodic_draws_nothing_and_is_batch_invariant(monkeypatch):
    sc = scene({"kind": "three_leg", "p": 0.3, "tan_psi": 0.8}, 16, 12,
               overload={"kind": "uniform", "B0": 2.0}, fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="reg")
    check(ref, out, 16, 1e-12)
    again = grainstress.run(sc.replace(**{"run.backend": "warp", "run.device": DEVICE, "ensemble.batch": 32}))
    assert_equivalent(out, again.dataset, rtol=0.0, atol=0.0)
    k = warp_kernel(sc)
    assert k.run_batch(0, 70).rng_calls == 0 and k.rng_calls == 0


def test_f64_three_leg_random_p_open_random_overload_counts_philox_calls(monkeypatch):
    W, H, R = 13, 10, 70
    sc = scene({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}, "tan_psi": 1.1}, W, H,
               boundary="open", overload={"kind": "random", "A0": 0.5, "mean": 1.0}, realisations=R)
    ref, out = run_both(sc, monkeypatch, scheme="reg", gpu_layout=True)
    check(ref, out, W, 1e-12)
    # open sides, one thread per realisation: one call per block of K = 2 columns per row for p,
    # and one per block for the overload of the top row
    assert warp_kernel(sc).run_batch(0, R).rng_calls == R * H * (-(-W // 2))


def test_f64_de_gennes_all_random_with_side_texture_and_correlation_lengths(monkeypatch):
    sc = scene(DG_ALL, 13, 10, boundary="open", overload={"kind": "random", "A0": 0.5, "mean": 1.0}, fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="reg", chunk=3, gpu_layout=True)
    check(ref, out, 13, 1e-12)


def test_f64_random_symmetric_angle_law_periodic_with_point_overload(monkeypatch):
    model = {**RW, "distribution": "angle", "sigma": 0.3, "corr_columns": 3, "corr_rows": 2}
    sc = scene(model, 14, 12, overload={"kind": "point", "column": 3, "magnitude": 2.5})
    ref, out = run_both(sc, monkeypatch, scheme="sweep")
    check(ref, out, 14, 1e-12)


def test_f64_mu_model_gaussian_and_double_scalar_shared_noise(monkeypatch):
    mu = {"kind": "mu_model", "c0": 0.5, "sigma": 0.15, "on": "mu_prime", "spread_t": 0.7, "spread_x": 0.9,
          "distribution": "gaussian"}
    ref, out = run_both(scene(mu, 12, 10, boundary="open"), monkeypatch, scheme="sweep")
    check(ref, out, 12, 1e-12)
    ds = {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.2, "sigma2": 0.3, "corr_rows": 3, "corr_columns": 2}
    ref, out = run_both(scene(ds, 15, 10, overload={"kind": "uniform", "B0": 1.0}), monkeypatch, scheme="reg")
    check(ref, out, 15, 1e-12)


def test_f64_fpa_side_texture_under_a_sandpile_pressure_profile(monkeypatch):
    model = {"kind": "de_gennes", "eta": 0.36, "tan_psi": 1.0, "mu": {"kind": "side", "value": -0.3}}
    H = 10
    sc = scene(model, 2 * H + 5, H, pile={"slope_deg": 45, "cap": 1}, pressure=True,
               realisations=3, batch=32, response=False, corr=False)
    ref, out = run_both(sc, monkeypatch, scheme="reg")
    check(ref, out, 2 * H + 5, 1e-12)
    assert float(ref.pressure_mean.sel(pressure_depth=H).sum()) > 0


def test_f64_rows_scheme_periodic_random_symmetric_uniform(monkeypatch):
    # W = 19 with 4-column strips: the last strip is short, the halos of the end strips wrap
    model = {**RW, "corr_columns": 2}
    sc = scene(model, 19, 10, overload={"kind": "random", "A0": 0.3, "mean": 0.5}, fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip=4, chunk=3, gpu_layout=True)
    check(ref, out, 19, 1e-12)


def test_f64_rows_scheme_open_de_gennes_all_random(monkeypatch):
    sc = scene(DG_ALL, 18, 9, boundary="open", overload={"kind": "point", "column": 0, "magnitude": 3.0})
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip=8, chunk=4, gpu_layout=True)
    check(ref, out, 18, 1e-12)


def test_f64_wide_silo_runs_the_rows_scheme_by_default(monkeypatch):
    # W = 1030 > sweep_max_width, not a multiple of the 64-column strip: 17 strips, the last short
    sc = scene({**RW, "distribution": "gaussian"}, 1030, 6, realisations=3, batch=32, fields=True)
    assert warp_kernel(sc).spec.scheme == "rows"
    ref, out = run_both(sc, monkeypatch)
    check(ref, out, 1030, 1e-12)


# -- float32 ----------------------------------------------------------------------------------------

def test_f32_three_leg_random_p_periodic_matches_exactly_and_calls_philox_once_per_4_columns(monkeypatch):
    W, H, R = 32, 16, 70
    sc = scene({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.6}}, W, H, precision="float32",
               realisations=R)
    ref, out = run_both(sc, monkeypatch, scheme="reg", gpu_layout=True)
    check(ref, out, W, 1e-12)
    # periodic sweep: W/4 blocks per row, plus the block of the wrapped left halo parent (column W-1);
    # the right halo (column 0) reuses the legs of parent 0
    assert warp_kernel(sc).run_batch(0, R).rng_calls == R * (H - 1) * (W // 4 + 1)


def test_f32_random_symmetric_uniform_open_matches_exactly(monkeypatch):
    sc = scene({**RW, "corr_rows": 2}, 15, 12, boundary="open", precision="float32",
               overload={"kind": "uniform", "B0": 1.5})
    ref, out = run_both(sc, monkeypatch, scheme="sweep")
    check(ref, out, 15, 1e-12)


def test_f32_benchmark_like_scene_histogram_only_runs_all_rows_in_one_sweep(monkeypatch):
    # no per-row observable: one launch for all rows (the benchmark scene, σzz/σxz histograms at the bottom)
    sc = scene(RW, 24, 20, precision="float32", depths=[20], response=False, corr=False, profile=False)
    k = warp_kernel(sc)
    assert k._rows_per_chunk(64) == 19 and k.spec.slots["n_row"] == 0
    ref, out = run_both(sc, monkeypatch, scheme="reg", gpu_layout=True)
    check(ref, out, 24, 1e-12)


def test_f32_de_gennes_gaussian_within_transcendental_rounding(monkeypatch):
    sc = scene(DG_ALL, 13, 12, precision="float32", overload={"kind": "random", "A0": 0.5, "mean": 1.0})
    ref, out = run_both(sc, monkeypatch, scheme="reg")
    check(ref, out, 13, rtol_f32(12), moved=2)


def test_f32_rows_scheme_angle_law_within_transcendental_rounding(monkeypatch):
    model = {**RW, "distribution": "angle", "sigma": 0.3}
    sc = scene(model, 21, 12, boundary="open", precision="float32", fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip=8, chunk=5)
    check(ref, out, 21, rtol_f32(12), moved=2)


# -- the register scheme ----------------------------------------------------------------------------

def test_register_scheme_is_chosen_when_the_row_fits_and_sweep_can_be_forced(monkeypatch):
    use_scheme(monkeypatch)
    three = {"kind": "three_leg", "p": 0.3}

    def chosen(width, precision, response, **kw):
        return warp_kernel(scene(three, width, 4, precision=precision, response=response, **kw)).spec.scheme

    # W·2 components·channels values, float64 twice the registers, at most MAX_REGISTERS = 128 (float32)
    # and 256 (float64: 64 columns ran REG 4.7x faster than SWEEP on an H100)
    assert (chosen(64, "float32", False), chosen(65, "float32", False), chosen(32, "float32", True),
            chosen(33, "float32", True)) == ("reg", "sweep", "reg", "sweep")
    assert (chosen(64, "float64", False), chosen(65, "float64", False), chosen(32, "float64", True),
            chosen(33, "float64", True)) == ("reg", "sweep", "reg", "sweep")
    monkeypatch.setattr(wt.TKernel, "use_registers", False)
    assert chosen(32, "float32", False) == "sweep"
    monkeypatch.setattr(wt.TKernel, "use_registers", True)
    monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", "sweep")
    assert chosen(32, "float32", False) == "sweep"
    # forced, up to FORCED_MAX_REGISTERS = 256
    monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", "reg")
    assert (chosen(64, "float32", True), chosen(64, "float64", False)) == ("reg", "reg")
    with pytest.raises(ValueError, match="does not fit in registers"):
        chosen(33, "float64", True)
    with pytest.raises(ValueError, match="does not fit in registers"):
        chosen(65, "float64", False)
    monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", "tile")
    with pytest.raises(ValueError, match="sweep, reg or rows"):
        chosen(32, "float32", False)


def test_reg_equals_sweep_bit_for_bit_f32_three_leg_random_p_response_fields_over_chunks(monkeypatch):
    sc = scene({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.6}}, 32, 12, precision="float32",
               overload={"kind": "random", "A0": 0.5, "mean": 1.0}, fields=True)
    reg_equals_sweep(sc, monkeypatch, chunk=4, gpu_layout=True)


def test_reg_equals_sweep_bit_for_bit_f64_de_gennes_open_outflow(monkeypatch):
    reg_equals_sweep(scene(DG_ALL, 13, 10, boundary="open"), monkeypatch, chunk=3)


def test_reg_equals_sweep_bit_for_bit_f32_side_texture_sandpile_pressure(monkeypatch):
    model = {"kind": "de_gennes", "eta": 0.36, "tan_psi": 1.0, "mu": {"kind": "side", "value": -0.3}}
    sc = scene(model, 25, 10, precision="float32", pile={"slope_deg": 45, "cap": 1}, pressure=True,
               realisations=3, batch=32, response=False, corr=False)
    reg_equals_sweep(sc, monkeypatch)


def test_f32_reg_side_texture_sandpile_pressure_response_over_chunks(monkeypatch):
    model = {"kind": "de_gennes", "eta": 0.36, "tan_psi": 1.0, "mu": {"kind": "side", "value": -0.3}}
    H = 10
    sc = scene(model, 2 * H + 5, H, precision="float32", pile={"slope_deg": 45, "cap": 1},
               pressure=True, realisations=37, batch=16)
    ref, out = run_both(sc, monkeypatch, scheme="reg", chunk=4)
    check(ref, out, 2 * H + 5, 1e-12)
