"""The Taichi backend (CPU) reproduces the NumPy reference, observable by observable.

Each case runs one small scene with ``grainstress.run`` on ``numpy`` and on
``taichi``/``cpu`` and compares ``res.dataset`` with
:func:`grainstress.testing.equivalence.assert_equivalent`.  Together the cases
cover every q family, N = 2, 3 and 5, periodic and open sides (with outflow),
the point response (centroid, averaged response, samples), every top overload,
float32 and float64, both kernel designs (``sweep``, ``rows``; they must give
the same bits), widths that are not a multiple of the Philox block, batches
that do not divide the ensemble (100 realisations in batches of 64), and the
``fixed`` family, which must draw no random number.  Each scene is a distinct
kernel specialisation (about 1-4 s of JIT compilation on 2 cores), so cases
combine several features.

Tolerances, |taichi - numpy| <= atol + rtol·|numpy| element-wise:

* float64, and float32 families without log/exp (N = 2 uniform/bounded,
  binary, fixed, arching of these): the state is computed with the same IEEE
  operations in the same order (``fast_math=False``: no contraction or
  reassociation; a child adds w_g then its legs in increasing k; the last leg
  is the remainder), except that in float64 NumPy's SIMD log/exp and the C
  library's may differ by one ulp (2^-52: <= (N + 3)·2^-52·H ~ 1e-13 after H
  rows, by the argument below).  The float64 statistics are summed in another
  order: NumPy sums a granule pairwise, Taichi per tile then merges with
  Chan's formula in realisation order.  Both are accurate to a few n·eps
  relative to the *summands*, n <= 32·40: ``rtol = 1e-12``, and an absolute
  floor ``atol = 1e-12·S`` (means, sems), ``1e-12·S²`` (variances),
  ``1e-12·n·S²`` (M2) with S the size of the summands (:func:`scales`), for
  results that are cancellations (<δw> on a periodic silo is 0 up to rounding;
  the M2 of a quantity equal in every realisation is 0 in Taichi but
  n·(1 ulp)² in NumPy).  Histogram counts are exactly equal (a change of bin
  would need a u within ~1e-13 of a bin edge), and without log/exp so are
  the response samples and full fields (``exact_rows``).
* float32 families with log/exp (uniform N >= 3, power, bounded N >= 3,
  arching of these): NumPy's SIMD logf/expf and the C library's differ by one
  ulp in ~20% of arguments, so a q_k differs by <= 2^-23 relative, and every
  other operation is the same IEEE float32 operation on possibly perturbed
  inputs (<= 2^-24 each).  A grain's legs then differ by <= (N+1)·2^-23·w in
  sum (the remainder leg absorbs the others' errors), and a child's sum adds
  N·2^-24·w.  Since Σ_k q_k = 1, the ℓ1 norm of a perturbation never grows
  from row to row, so after H rows the site-summed discrepancy is at most
  c32·Σw with c32 = (N + 3)·2^-23·H.  Hence rtol = atol/S = c32 for means,
  2·c32 for quadratic observables (variances, M2, correlations), and
  pointwise values (samples, fields) within c32·W·S.  A histogram count
  changes only when a u lies within that distance of a bin edge; at most
  ``moved`` = 3 values may change bin per scene (none did in these scenes).
"""
import math

import numpy as np
import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.models.q.taichi import program as tprog  # noqa: E402
from grainstress.backends.taichi import runtime  # noqa: E402
from grainstress.models.q.taichi.kernel import QKernel  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402
from grainstress.testing.equivalence import assert_equivalent  # noqa: E402

from tests.helpers.equivalence import check_within, moment_floors, same_bits  # noqa: E402  (same directory)

HIST = ("hist_counts", "hist_under", "hist_over", "hist_density")


def scene(width, height, legs, q, boundary="periodic", precision="float64", realisations=100, batch=64,
          overload=None, depths=None, response=True, corr=True, fields=False, source=None):
    depths = depths or [1, height // 2, height]
    observe = {"depths": depths, "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
               "outflow": boundary == "open", "fields": fields}
    if response:
        observe["response"] = {"depths": depths, "samples": 3}
        if source is not None:
            observe["response"]["source"] = source
    if corr:
        observe["correlation"] = {"max_lag": min(4, width // 2)}
    return grainstress.Scene.from_dict({
        "silo": {"width": width, "height": height, "boundary": boundary},
        "model": {"legs": legs, "q": q}, "load": {"overload": overload or {"kind": "none"}},
        "ensemble": {"realisations": realisations, "seed": 7, "batch": batch},
        "observe": observe, "run": {"backend": "numpy", "precision": precision}})


def taichi_scene(sc):
    return sc.replace(**{"run.backend": "taichi", "run.device": "cpu"})


def run_both(sc):
    ref = grainstress.run(sc).dataset
    out = grainstress.run(taichi_scene(sc)).dataset
    assert (ref.attrs["backend"], out.attrs["backend"], out.attrs["device"]) == ("numpy", "taichi", "cpu")
    return ref, out


def scales(ref, width):
    """S, the size of the summands of each observable's statistics."""
    def typical(key):
        m = np.abs(ref[f"{key}_mean"].values)
        s = np.sqrt(np.nan_to_num(ref[f"{key}_var"].values))
        return float(np.nanmax(m) + np.nanmax(s))
    out = {"response": 1.0, "centroid": width / 2, "centroid2": (width / 2) ** 2}
    for key in ("profile", "hist_u", "outflow", "corr"):
        if f"{key}_mean" in ref:
            out[key] = typical(key)
    if "corr_mean" in ref:
        out["corr_mean"] = math.sqrt(float(np.nanmax(ref["corr_mean"].values[:, 0])))
    return out


def tolerances(ref, width, c):
    """atol per variable for a relative rounding bound c (module docstring)."""
    S = scales(ref, width)
    atol = {}
    for key, s in S.items():
        if f"{key}_mean" in ref:
            atol.update(moment_floors(ref, key, c, s))
    if "corr" in S:
        atol["correlation"] = c * S["corr"]
    w_scale = S.get("profile", 1.0)
    atol.update({"response_samples": c * width, "field_w": c * width * w_scale, "field_g": c * width})
    return atol


def check(ref, out, width, c, moved=0, exact_rows=True):
    """Histogram counts exact (or within ``moved`` values changing bin), then every other variable."""
    check_within(ref, out, c, lambda r: tolerances(r, width, c), HIST, moved=moved, exact_rows=exact_rows)


def c32(legs, height):
    return (legs + 3) * 2.0 ** -23 * height




# -- float64 ------------------------------------------------------------------------------------

def test_taichi_f64_periodic_N2_uniform_random_overload_matches_numpy():
    """Batches of 64 for 100 realisations (a short last batch and a short last granule)."""
    sc = scene(16, 12, 2, {"family": "uniform"}, overload={"kind": "random", "A0": 0.5, "mean": 1.0},
               fields=True)
    ref, out = run_both(sc)
    check(ref, out, 16, 1e-12)
    # batch-size invariance: the same bits in batches of 32 (and run to run)
    again = grainstress.run(taichi_scene(sc).replace(**{"ensemble.batch": 32})).dataset
    assert_equivalent(out, again, rtol=0.0, atol=0.0)


def test_taichi_f64_open_N3_power_matches_numpy():
    # W = 13: the last float64 Philox block (2 columns) is partial
    sc = scene(13, 10, 3, {"family": "power", "gamma": 0.5}, boundary="open",
               overload={"kind": "uniform", "B0": 2.0})
    ref, out = run_both(sc)
    check(ref, out, 13, 1e-12, exact_rows=False)   # log/exp: one ulp apart, not bit for bit


def test_taichi_f64_periodic_N5_arching_bounded_matches_numpy():
    sc = scene(12, 9, 5, {"family": "arching", "p_arch": 0.3, "base": {"family": "bounded", "q_max": 0.5}},
               realisations=40, batch=32, overload={"kind": "point", "column": 2, "magnitude": 3.0})
    ref, out = run_both(sc)
    check(ref, out, 12, 1e-12, exact_rows=False)


def test_taichi_f64_fixed_q_draws_no_random_number_and_matches_numpy():
    sc = scene(12, 8, 5, {"family": "fixed"}, boundary="open", realisations=40, batch=32,
               overload={"kind": "point", "column": 5, "magnitude": 3.0})
    ref, out = run_both(sc)
    check(ref, out, 12, 1e-12)
    k = QKernel(plan_from_scene(taichi_scene(sc)), "cpu")
    assert k.run_batch(0, 40).rng_calls == 0
    assert k.rng_calls == 0


def test_taichi_f64_two_pass_step_for_rows_narrower_than_2N_matches_numpy():
    """W = 8 < 2N: the sweep emits the leg amounts, then gathers them (not the register window)."""
    sc = scene(8, 9, 5, {"family": "uniform"}, realisations=40, batch=32,
               overload={"kind": "random", "A0": 0.2, "mean": 0.0})
    plan = plan_from_scene(taichi_scene(sc))
    assert not tprog.program(plan, "cpu", "sweep").windowed
    ref, out = run_both(sc)
    check(ref, out, 8, 1e-12, exact_rows=False)


def test_taichi_rows_design_matches_sweep_bit_for_bit_across_tile_seams():
    """W = 1030 spans two reduction tiles (1024 + 6 columns): halos, lags and merges cross the seam.

    Both designs are forced (``auto`` takes rows only with >= 3 threads per realisation).
    Open sides, N = 3, the response source on the seam."""
    W, H, R = 1030, 6, 3
    sc = scene(W, H, 3, {"family": "uniform"}, boundary="open", realisations=R, batch=32,
               source=1023, overload={"kind": "random", "A0": 0.3, "mean": 0.0})
    plan = plan_from_scene(taichi_scene(sc))
    sweep = QKernel(plan, "cpu", design="sweep").run_batch(0, R)
    rows = QKernel(plan, "cpu", design="rows").run_batch(0, R)
    same_bits(sweep, rows)
    assert sweep.rng_calls == rows.rng_calls == R * (H - 1) * 3 * (W // 2) + R * (W // 2)
    assert QKernel(plan, "cpu").design_for(1) == ("rows" if runtime.cpu_threads() >= 3 else "sweep")
    assert QKernel(plan, "cpu").design_for(64) == "sweep"
    ref, out = run_both(sc)
    check(ref, out, W, 1e-12, exact_rows=False)


# -- float32 ------------------------------------------------------------------------------------

def test_taichi_f32_periodic_N2_uniform_matches_numpy_and_calls_philox_once_per_4_columns():
    R, W, H = 100, 32, 40
    sc = scene(W, H, 2, {"family": "uniform"}, precision="float32", depths=[1, 20, H], fields=True)
    ref, out = run_both(sc)
    check(ref, out, W, 1e-12)   # no log/exp: the same float32 bits as NumPy
    k = QKernel(plan_from_scene(taichi_scene(sc)), "cpu")
    # one Philox4x32-10 evaluation per block of 4 parents per row (one draw per grain)
    assert k.run_batch(0, R).rng_calls == R * (H - 1) * (W // 4)


def test_taichi_f32_open_N2_binary_and_bounded_match_numpy_bit_for_bit():
    for q in ({"family": "binary"}, {"family": "bounded", "q_max": 0.8}):
        sc = scene(18, 14, 2, q, boundary="open", precision="float32", realisations=40, batch=32,
                   overload={"kind": "random", "A0": 0.4, "mean": 0.5})
        ref, out = run_both(sc)
        check(ref, out, 18, 1e-12)


def test_taichi_f32_periodic_N5_uniform_within_log_rounding():
    # W = 21: the last float32 Philox block (4 columns) has one column
    sc = scene(21, 12, 5, {"family": "uniform"}, precision="float32")
    ref, out = run_both(sc)
    check(ref, out, 21, 2 * c32(5, 12), moved=3, exact_rows=False)


def test_taichi_f32_open_N3_arching_power_within_log_rounding():
    sc = scene(15, 20, 3, {"family": "arching", "p_arch": 0.25, "base": {"family": "power", "gamma": 1.5}},
               boundary="open", precision="float32", realisations=40, batch=32)
    ref, out = run_both(sc)
    check(ref, out, 15, 2 * c32(3, 20), moved=3, exact_rows=False)


# -- contract -----------------------------------------------------------------------------------

def test_taichi_kernel_contract_and_absent_effects_cost_nothing():
    sc = scene(8, 6, 2, {"family": "uniform"}, realisations=40, batch=32, response=False, corr=False)
    sc = taichi_scene(sc).replace(**{"observe.histogram": None, "observe.depths": []})
    plan = plan_from_scene(sc)
    k = QKernel(plan, "cpu")
    assert (k.backend, k.device, k.backend_version) == ("taichi", "cpu", runtime.version())
    res = k.run_batch(0, 40)
    assert [sorted(g) for g in res.granules] == [["profile"], ["profile"]]
    assert [int(g["profile"].n[0]) for g in res.granules] == [32 * 8, 8 * 8]
    buf = k._bufs["sweep"]
    # no response channel; no leg amounts in memory (register window), no histogram, correlation or
    # response partials: one-element placeholders
    assert buf.S.shape == (64 * 1 * 2 * 8,)
    for name in ("T", "PH", "PC", "RS", "HC", "AH", "AC", "AR", "FW"):
        assert getattr(buf, name).shape == (1,) * len(getattr(buf, name).shape), name
    # a second, different architecture is refused, not silently switched
    if runtime.current() == "cpu":
        with pytest.raises(RuntimeError, match="already initialised"):
            runtime.ensure("cuda")


def test_taichi_kernels_are_cached_on_the_plan_not_on_the_seed():
    a = plan_from_scene(taichi_scene(scene(8, 4, 2, {"family": "binary"}, realisations=32)))
    b = plan_from_scene(taichi_scene(scene(8, 4, 2, {"family": "binary"}, realisations=32)).replace(
        **{"ensemble.seed": 99}))
    assert tprog.program(a, "cpu", "sweep") is tprog.program(b, "cpu", "sweep")
    ra, rb = QKernel(a, "cpu").run_batch(0, 32), QKernel(b, "cpu").run_batch(0, 32)
    assert not np.array_equal(ra.granules[0]["profile"].m2, rb.granules[0]["profile"].m2)


def test_taichi_philox7_matches_numpy_and_draws_other_numbers():
    # run.rng = "philox4x32-7": the same counters and word maps with seven rounds; float32 N = 2 uniform
    # has no log/exp, so the state is the reference's IEEE arithmetic (1e-12 from the statistics sums)
    sc = scene(24, 12, 2, {"family": "uniform"}, precision="float32", realisations=70,
               overload={"kind": "random", "A0": 0.3, "mean": 1.0}).replace(**{"run.rng": "philox4x32-7"})
    ref, out = run_both(sc)
    check(ref, out, 24, 1e-12)
    ten = grainstress.run(sc.replace(**{"run.rng": "philox4x32-10"})).dataset
    assert not np.array_equal(ten["profile_m2"].values, ref["profile_m2"].values)
