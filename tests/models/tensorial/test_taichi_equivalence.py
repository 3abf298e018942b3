"""The Taichi tensorial backend (CPU) reproduces the NumPy reference, observable by observable.

Each case runs one small scene with ``grainstress.run`` on ``numpy`` and on
``taichi``/``cpu`` and compares ``res.dataset`` with
:func:`grainstress.testing.equivalence.assert_equivalent`.  Together the cases
cover the three-leg model (eqs. ``wemicro1``/``wemicro2``) with fixed p and
random p (p_M = 1 too), the de Gennes family (eqs. ``equiF1bis``/
``equiF2bis``) with constant, uniform, gaussian and angle-recipe random
coefficients, correlation lengths > 1, shared noises (the double-scalar
preset, eqs. ``msc1``/``msc2``), the side texture μ·sign(x) (FPA) with a
sandpile and its pressure profile, the RW (eqs. ``CRR``, ``RW``) and μ-model
(``cas1et4``) presets, periodic and open sides (with outflow), the point
response (R, R_s, centroid, peaks, samples), uniform, random and point
overloads, float32 and float64, widths that are not a multiple of the
Philox block, a batch that does not divide the ensemble (100
realisations in batches of 64), and both kernel designs (``sweep``,
``rows``: they must give the same bits).  Each scene is a distinct kernel
specialisation (about 1-2 s of JIT compilation on 2 cores), so cases
combine several features.

Tolerances, |taichi - numpy| <= atol + rtol·|numpy| element-wise:

* float64, and float32 without transcendental functions (three-leg with
  fixed or random p, uniform-law and side-textured coefficients): the state
  is computed with the same IEEE operations in the same order
  (``fast_math=False``: no contraction or reassociation; each parent's
  legs T(±1) = ½(d·F ± r·flux), T(0) the remainder; a child sums body +
  T(+1) of j-1 + T(0) of j + T(-1) of j+1).  Only libm may differ: in
  float64, NumPy's SIMD log/cos/tan and LLVM's may differ by one ulp,
  which propagates as in the float32 case below with 2^-52 for 2^-23:
  scenes with gaussian or angle noise use rtol = max(1e-12, c64),
  c64 = ν·2^-52·H·Λ^H (:func:`c64`, 4e-12 to 2e-11 here).  The
  float64 statistics are summed in another order (NumPy: pairwise over a
  granule; Taichi: a row per realisation, then Chan merges in realisation
  order), each accurate to a few n·eps relative to the *summands*, n <=
  32·16: ``rtol = 1e-12``, with absolute floors ``1e-12·S`` (means, sems),
  ``1e-12·S²`` (variances) and ``1e-12·n·S²`` (M2), S the size of the
  summands (:func:`scales`), for results that are cancellations (σxz and
  the centroid average to 0 up to rounding; the M2 of a deterministic
  quantity is 0 in Taichi and n·(1 ulp)² in NumPy).  Histogram counts are
  exactly equal, and so are the response samples and full fields when no
  transcendental function is involved (``exact_rows``).
* float32 with transcendental functions (gaussian: log, cos; angle: tan):
  NumPy's SIMD float32 libm and LLVM's differ by one ulp in some
  arguments, so a coefficient differs by <= ν·2^-23 relative (ν = 4: the
  law's 2-3 roundings after the libm call).  A grain's perturbed
  coefficient changes its legs by <= ν·2^-23·r·|c|·|F|, and the emission
  map multiplies the ℓ1 norm of any perturbation of (F_t, F_x) by at most
  Λ = 1 + r·max(|η| + |μ'|, |η'| + |μ|) per row (its column sums: a
  parent's legs of F_t total |F_t|·(1 + r|μ'|) + r|η||F_t| in the two
  components, those of F_x |F_x|·(1 + r|μ|) + r|η'||F_x|; extreme
  coefficient values); so after H rows the site-summed discrepancy is at most
  c32·Σ|F| with c32 = ν·2^-23·H·Λ^H (:func:`c32`).  Hence rtol = c32 for
  means, 2·c32 for quadratic observables, pointwise values within c32·W·S;
  a histogram count changes only if a value lies that close to a bin edge
  (``moved`` <= 3 values per scene).  Λ^H makes this bound loose, so these
  scenes are short (H = 6: c32 ~ 1e-4; the observed differences are ~1e-7).

On CUDA (``test_taichi_tensorial_cuda_*``, run in a child process because
Taichi holds one architecture per process, as ``test_taichi_cuda`` does)
LLVM's NVPTX back end may contract a·b + c into an FMA and libdevice is
not NumPy's libm, so nothing is expected bit for bit: every operation may
differ by one rounding, which propagates as above: float64 within c64,
float32 within 2·c32 (short scenes), counts within ``moved``.
"""
import math

import numpy as np
import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.backends.select import cuda_present  # noqa: E402
from grainstress.backends.taichi import runtime  # noqa: E402
from grainstress.models.tensorial.taichi.kernel import TKernel  # noqa: E402
from grainstress.models.tensorial.taichi.sweep import tprogram  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402
from grainstress.testing.equivalence import assert_equivalent  # noqa: E402

from tests.helpers.equivalence import check_within, enter_taichi_cuda_case, moment_floors, run_cuda_child  # noqa: E402
from tests.helpers.equivalence import same_bits  # noqa: E402

HIST = ("hist_counts", "hist_under", "hist_over", "hist_density", "hist_negative_fraction")
CHILD = "GRAINSTRESS_TAICHI_TENSORIAL_CUDA_CHILD"


def scene(model, width=16, height=10, boundary="periodic", precision="float64", realisations=100, batch=64,
          overload=None, response=True, corr=True, fields=False, pressure=False, pile=None, source=None):
    depths = [1, height // 2, height]
    observe = {"depths": depths, "histogram": {"bins": 10, "u_max": 3.0}, "profile": True,
               "outflow": boundary == "open", "fields": fields, "pressure": pressure}
    if response:
        observe["response"] = {"depths": depths[1:], "samples": 3}
        if source is not None:
            observe["response"]["source"] = source
    if corr:
        observe["correlation"] = {"max_lag": min(4, width // 2)}
    d = {"silo": {"width": width, "height": height, "boundary": boundary}, "model": model,
         "load": {"overload": overload or {"kind": "none"}},
         "ensemble": {"realisations": realisations, "seed": 11, "batch": batch},
         "observe": observe, "run": {"backend": "numpy", "precision": precision}}
    if pile is not None:
        d["pile"] = pile
    return grainstress.Scene.from_dict(d)


def on_taichi(sc, device="cpu"):
    return sc.replace(**{"run.backend": "taichi", "run.device": device})


def run_both(sc, device="cpu"):
    ref = grainstress.run(sc).dataset
    out = grainstress.run(on_taichi(sc, device)).dataset
    assert (ref.attrs["backend"], out.attrs["backend"], out.attrs["device"]) == ("numpy", "taichi", device)
    return ref, out


# observables whose summands have a known size (response of a unit source, x up to W/2)
def _fixed_scales(W):
    return {"response": 1.0, "response_shear": 1.0, "peak_mass": 1.0, "centroid": W / 2, "centroid2": (W / 2) ** 2,
            "peak_x": W / 2, "peak_sep": W, "peak_var": (W / 2) ** 2}


def scales(ref, width):
    """S, the size of the summands of each observable family (``<family>_mean`` in the dataset)."""
    def typical(key):
        m = np.abs(ref[f"{key}_mean"].values)
        s = np.sqrt(np.abs(np.nan_to_num(ref[f"{key}_var"].values))) if f"{key}_var" in ref else 0.0
        return float(np.nanmax(m) + np.nanmax(s)) if m.size else 0.0
    fams = {v[:-5] for v in ref.data_vars if v.endswith("_mean") and f"{v[:-5]}_m2" in ref}
    force = typical("profile") if "profile" in fams else 1.0
    fixed = _fixed_scales(width)
    out = {f: fixed.get(f, max(typical(f), force)) for f in fams}
    if "corr_mean" in out and "corr" in out:
        out["corr_mean"] = math.sqrt(out["corr"])
    return out


def tolerances(ref, width, c):
    """atol per variable for a relative rounding bound c (module docstring)."""
    atol = {}
    for key, s in scales(ref, width).items():
        atol.update(moment_floors(ref, key, c, s))
    derived = {"peak_width": width / 2, "cone_speed": float(width)}
    for v in ref.data_vars:          # derived variables (correlation, cone speed, widths, densities): the size
        base = v[:-4] if v.endswith("_sem") else v       # of the value (its sem shares it)
        if v not in atol and np.issubdtype(ref[v].dtype, np.floating) and ref[v].size:
            vals = np.abs(ref[base if base in ref else v].values)     # hist_density_sem: its value's gone with HIST
            size = float(np.nanmax(vals)) if np.isfinite(vals).any() else 0.0
            atol[v] = c * max(size, derived.get(base, 0.0))
    S = scales(ref, width)
    atol.update({"response_samples": c * width, "field_g": c * width,
                 "field_w": c * width * S.get("profile", 1.0)})
    return atol


def check(ref, out, width, c, moved=0, exact_rows=True):
    """Histogram counts exact (or within ``moved`` values changing bin), then every other variable."""
    check_within(ref, out, c, lambda r: tolerances(r, width, c), HIST, moved=moved, exact_rows=exact_rows)


def gain(sc) -> float:
    """Λ = 1 + r·max(|η| + |μ'|, |η'| + |μ|) over the extreme coefficient values (module docstring)."""
    plan = plan_from_scene(sc)
    ext = {}
    m = sc.model
    coefs = m.coefficients() if hasattr(m, "coefficients") else {}
    for name in ("eta", "eta_prime", "mu", "mu_prime"):
        c = coefs.get(name)
        if c is None or c.kind != "random":
            ext[name] = abs(plan.coef[name].mean)
        else:
            lo, hi = c.v_range()
            ext[name] = max(abs(c.value_at(lo)), abs(c.value_at(hi)))
    return 1.0 + plan.r * max(ext["eta"] + ext["mu_prime"], ext["eta_prime"] + ext["mu"])


def c32(sc) -> float:
    H = sc.silo.height
    return 4 * 2.0 ** -23 * H * gain(sc) ** H


def c64(sc) -> float:
    """The float64 libm bound: c32 with 2^-52 for 2^-23, never below the summation-order 1e-12."""
    return max(1e-12, c32(sc) * 2.0 ** -29)


def rng_calls(sc, R=None) -> int:
    return TKernel(plan_from_scene(on_taichi(sc)), "cpu").run_batch(0, R or sc.ensemble.realisations).rng_calls


# -- models -------------------------------------------------------------------------------------
THREE_LEG = {"kind": "three_leg", "p": 0.3, "tan_psi": 0.8}
THREE_LEG_PM1 = {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}}
RW_CORR = {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.15, "distribution": "gaussian",
           "corr_rows": 3, "corr_columns": 2}
RW_ANGLE = {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.3, "distribution": "angle", "tan_psi": 1.2}
MU_PRIME = {"kind": "mu_model", "c0": 0.5, "sigma": 0.1, "on": "mu_prime", "spread_t": 0.8, "spread_x": 0.8}
DOUBLE = {"kind": "double_scalar", "c0": 0.6, "sigma1": 0.08, "sigma2": 0.15, "corr_columns": 3}
DE_GENNES_CONST = {"kind": "de_gennes", "eta": 0.3, "eta_prime": 0.9, "mu": 0.1, "mu_prime": -0.05,
                   "spread_t": 0.9, "spread_x": 0.7}
DE_GENNES_UNIFORM = {"kind": "de_gennes", "eta": {"kind": "random", "mean": 0.4, "sigma": 0.2},
                     "eta_prime": {"kind": "random", "mean": 1.0, "sigma": 0.1},
                     "mu": {"kind": "random", "mean": 0.0, "scale": 0.2, "sigma": 0.3}, "corr_rows": 2}
FPA = {"kind": "de_gennes", "eta": 0.36, "mu": {"kind": "side", "value": 0.15}}


# -- float64 ------------------------------------------------------------------------------------

def test_f64_three_leg_fixed_p_random_overload_matches_numpy_batch_invariant():
    """100 realisations in batches of 64: a short last batch and a short last granule."""
    sc = scene(THREE_LEG, width=13, overload={"kind": "random", "A0": 0.5, "mean": 1.0}, fields=True)
    ref, out = run_both(sc)
    check(ref, out, 13, 1e-12)
    again = grainstress.run(on_taichi(sc).replace(**{"ensemble.batch": 32})).dataset
    assert_equivalent(out, again, rtol=0.0, atol=0.0)
    # only the overload draws: one Philox call per 2 columns (float64) of the top row
    assert rng_calls(sc) == 100 * 7


def test_f64_three_leg_random_p_max_1_open_matches_numpy():
    sc = scene(THREE_LEG_PM1, width=12, height=9, boundary="open", overload={"kind": "uniform", "B0": 2.0})
    ref, out = run_both(sc)
    check(ref, out, 12, 1e-12)
    assert rng_calls(sc, 40) == 40 * (9 - 1) * 6    # p per grain, every parent row


def test_f64_de_gennes_constant_mu_draws_nothing_and_matches_numpy():
    sc = scene(DE_GENNES_CONST, width=14, boundary="open", realisations=40, batch=32,
               overload={"kind": "point", "column": 4, "magnitude": 3.0})
    ref, out = run_both(sc)
    check(ref, out, 14, 1e-12)
    k = TKernel(plan_from_scene(on_taichi(sc)), "cpu")
    assert k.run_batch(0, 40).rng_calls == 0 and k.rng_calls == 0
    assert k._buf.CB.shape == (1,)        # no coefficient rows for constant coefficients


def test_f64_random_symmetric_gaussian_correlated_noise_matches_numpy():
    """ℓ_t = 3, ℓ_x = 2 on W = 15: 8 noise columns, 4 Philox blocks, coefficients redrawn every 3rd row."""
    sc = scene(RW_CORR, width=15, height=11, overload={"kind": "uniform", "B0": 1.0})
    ref, out = run_both(sc)
    check(ref, out, 15, c64(sc), exact_rows=False)   # log/cos: NumPy's and LLVM's may be one ulp apart
    noise_rows = len(range(0, 11 - 1, 3))
    assert rng_calls(sc, 40) == 40 * noise_rows * 2 * 4    # 2 draws (Box-Muller) per noise column


def test_f64_de_gennes_uniform_eta_etap_mu_open_matches_numpy():
    sc = scene(DE_GENNES_UNIFORM, width=13, height=12, boundary="open", realisations=40, batch=32,
               source=4, overload={"kind": "random", "A0": 0.3, "mean": 0.5})
    ref, out = run_both(sc)
    check(ref, out, 13, 1e-12)


def test_f64_angle_recipe_and_mu_model_match_numpy():
    for model, boundary in ((RW_ANGLE, "open"), (MU_PRIME, "periodic")):
        sc = scene(model, width=12, height=10, boundary=boundary, realisations=40, batch=32)
        ref, out = run_both(sc)
        check(ref, out, 12, c64(sc), exact_rows=False)


def test_f64_double_scalar_shared_noise_matches_numpy():
    """η, η' share slot 1 (draw 2) and μ, μ' slot 2 (draw 4): two Philox draws per noise column, not four."""
    sc = scene(DOUBLE, width=14, height=10, realisations=40, batch=32)
    ref, out = run_both(sc)
    check(ref, out, 14, 1e-12)
    assert rng_calls(sc, 40) == 40 * 9 * 2 * 3        # 5 noise columns -> 3 blocks of 2


def test_f64_fpa_side_texture_sandpile_pressure_matches_numpy():
    sc = scene(FPA, width=31, height=10, realisations=40, batch=32, pressure=True, fields=True,
               pile={"slope_deg": 40.0, "cap": 2})
    ref, out = run_both(sc)
    assert "pressure_mean" in ref
    check(ref, out, 31, 1e-12)


# -- float32 ------------------------------------------------------------------------------------

def test_f32_three_leg_random_p_and_uniform_rw_match_numpy_bit_for_bit():
    """No transcendental function: the same float32 bits as NumPy (W = 13, 21: partial Philox blocks)."""
    rw = {"kind": "random_symmetric", "c0": 0.7, "sigma": 0.2, "corr_columns": 5}
    for model, W, boundary in (({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.7}}, 13, "open"),
                               (rw, 21, "periodic")):
        sc = scene(model, width=W, height=12, boundary=boundary, precision="float32", realisations=40, batch=32,
                   fields=True)
        ref, out = run_both(sc)
        check(ref, out, W, 1e-12)


def test_f32_angle_and_gaussian_within_libm_rounding():
    ds = {**DOUBLE, "distribution": "gaussian", "sigma1": 0.04, "sigma2": 0.08}
    for model in (RW_ANGLE, ds):
        sc = scene(model, width=16, height=6, precision="float32", realisations=40, batch=32)
        assert c32(sc) < 1e-3
        ref, out = run_both(sc)
        check(ref, out, 16, 2 * c32(sc), moved=3, exact_rows=False)


# -- designs ------------------------------------------------------------------------------------



def test_chunks_of_rows_give_the_same_bits(monkeypatch):
    """A partials budget of 4 rows: the sweep restarts every 4 rows, inside a noise block of ℓ_t = 3 rows
    (the state and the coefficient rows persist across launches)."""
    from grainstress.models.tensorial.taichi import kernel as tmod
    plan = plan_from_scene(on_taichi(scene(RW_CORR, width=15, height=11, realisations=40, batch=32)))
    whole = TKernel(plan, "cpu").run_batch(0, 40)
    sp = TKernel(plan, "cpu").spec
    monkeypatch.setattr(tmod, "PARTIAL_BUDGET_BYTES", 4 * 64 * sp.NPR * 8)
    for design in ("sweep", "rows"):
        k = TKernel(plan, "cpu", design=design)
        chunked = k.run_batch(0, 40)
        assert k._buf.rows_per_chunk == 4
        same_bits(whole, chunked)
        assert chunked.rng_calls == whole.rng_calls


def test_rows_design_and_b_last_layout_match_sweep_bit_for_bit():
    """The row-parallel design (children gathered from recomputed parent legs) and the CUDA sweep's
    layout give the sweep's bits."""
    cases = [(THREE_LEG_PM1, dict(width=13, boundary="open", overload={"kind": "random", "A0": 0.5, "mean": 1.0})),
             ({**DOUBLE, "distribution": "gaussian", "sigma1": 0.04, "sigma2": 0.08, "corr_rows": 2},
              dict(width=14, precision="float32"))]
    for model, kw in cases:
        plan = plan_from_scene(on_taichi(scene(model, realisations=40, batch=32, **kw)))
        sweep = TKernel(plan, "cpu", design="sweep").run_batch(0, 40)
        rows = TKernel(plan, "cpu", design="rows").run_batch(0, 40)
        same_bits(sweep, rows)
        assert sweep.rng_calls == rows.rng_calls > 0
        # the CUDA sweep's layout (realisation index last), run on the CPU
        same_bits(sweep, TKernel(plan, "cpu", design="sweep", b_last=True).run_batch(0, 40))
    wide = plan_from_scene(on_taichi(scene(THREE_LEG, width=2048, height=3, realisations=1, response=False,
                                           corr=False)))
    assert TKernel(wide, "cpu").design_for(1) == ("rows" if runtime.cpu_threads() >= 3 else "sweep")
    assert TKernel(wide, "cpu").design_for(64) == "sweep"


# -- contract -----------------------------------------------------------------------------------

def test_tensorial_kernel_contract_absent_effects_and_seed_free_cache():
    sc = on_taichi(scene(THREE_LEG, width=8, height=6, realisations=40, batch=32, response=False, corr=False))
    sc = sc.replace(**{"observe.histogram": None, "observe.depths": []})
    plan = plan_from_scene(sc)
    k = TKernel(plan, "cpu")
    assert (k.backend, k.device, k.backend_version) == ("taichi", "cpu", runtime.version())
    assert k.batch_budget_bytes > 0
    res = k.run_batch(0, 40)
    assert [sorted(g) for g in res.granules] == [["profile", "profile_shear"]] * 2
    assert [int(g["profile"].n[0]) for g in res.granules] == [32 * 8, 8 * 8]
    assert res.rng_calls == 0
    buf = k._buf
    assert buf.S.shape == (64 * 2 * 2 * 8,)       # (F_t, F_x) x 2 rows: no response channels
    for name in ("CB", "PH", "PHC", "PC", "RS", "PP", "FW", "AH", "HC", "AS", "AC", "AR", "AP"):
        assert getattr(buf, name).shape == (1,) * len(getattr(buf, name).shape), name
    other = plan_from_scene(sc.replace(**{"ensemble.seed": 99}))
    assert tprogram(plan, "cpu") is tprogram(other, "cpu")
    rb = TKernel(other, "cpu").run_batch(0, 40)
    np.testing.assert_array_equal(res.granules[0]["profile"].mean, rb.granules[0]["profile"].mean)  # no noise
    if runtime.current() == "cpu":
        with pytest.raises(RuntimeError, match="already initialised"):
            runtime.ensure("cuda")


# -- CUDA (child process) -----------------------------------------------------------------------
CUDA_CASES = [  # (model, scene keywords, float32?)
    (THREE_LEG, dict(width=13, overload={"kind": "random", "A0": 0.5, "mean": 1.0}), False),
    (DE_GENNES_UNIFORM, dict(width=13, height=12, boundary="open", source=4), False),
    (FPA, dict(width=31, pressure=True, pile={"slope_deg": 40.0, "cap": 2}), False),
    (RW_ANGLE, dict(width=16, height=6), True),
    (DOUBLE, dict(width=14, height=6, boundary="open"), True),
]


@pytest.mark.gpu
@pytest.mark.skipif(not cuda_present(), reason="needs a CUDA device")
def test_taichi_tensorial_cuda_cases_in_a_child_process():
    run_cuda_child(__file__, CHILD, "cuda_matches_numpy")


@pytest.mark.gpu
@pytest.mark.parametrize("design", ["sweep", "rows"])
@pytest.mark.parametrize("case", range(len(CUDA_CASES)))
def test_taichi_tensorial_cuda_matches_numpy(case, design, monkeypatch):
    enter_taichi_cuda_case(CHILD, monkeypatch, TKernel, design)
    model, kw, f32 = CUDA_CASES[case]
    sc = scene(model, precision="float32" if f32 else "float64", realisations=40, batch=32, **kw)
    ref, out = run_both(sc, "cuda")
    check(ref, out, kw["width"], 2 * c32(sc) if f32 else c64(sc), moved=3, exact_rows=False)
