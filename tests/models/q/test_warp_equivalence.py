"""The Warp backend (CPU device) reproduces the NumPy reference, observable by observable.

Each case runs one small scene on ``numpy`` and on ``warp``/``cpu`` and compares
``res.dataset`` with :func:`grainstress.testing.equivalence.assert_equivalent`.
Cases are grouped so that each compiles one Warp module (a few seconds on CPU):
every q family, N = 2, 3, 5, periodic and open sides, the point response, the
four top overloads, float32 and float64, both kernel schemes (``sweep``:
a thread per realisation; ``rows``: a thread per strip of columns, forced here on
narrow silos with tiny strips and short row chunks so that halos, wrapped Philox
blocks and chunk boundaries all occur; ``reg``: ``sweep`` with the row in
registers, what narrow silos run by default; ``reg1``: ``reg`` with one row body for
both parities (even N, periodic: the child picked at run time from t % 2); ``tile``: ``rows`` with T rows per
launch from a window in registers, what wide silos run by default, which must
also give the bits of ``rows``), and batches that do not divide the ensemble.

Tolerances (|warp - numpy| <= atol + rtol·|numpy|, element-wise):

* float64, and float32 families without log/exp (N = 2 uniform/bounded, binary,
  fixed, arching of these): the state is the same IEEE arithmetic in the same
  order (no FMA contraction, same summation order inside a child), so the only
  differences come from the order of the float64 statistics sums (pairwise in
  NumPy, sequential here, and shifted sums for site moments): ``rtol = 1e-12``
  (>= n·eps for the n <= 32·40 terms of a granule sum).  Where a result is a
  cancellation of terms of size S (e.g. <δw> = 0 on periodic silos, the M2 of a
  quantity that is the same in every realisation), the error is absolute:
  ``atol = rtol·S`` for means and sems, ``rtol·S²`` for variances and
  ``rtol·S²·n`` for M2, with S the natural scale of the observable (max <w> for
  the profile and outflow, 1 for u = w/<w> and the response, W/2 for the
  centroid, max C(0) for a(x), √C(0) for <δw>).  Histogram counts are exact.
* float32 families with log/exp (uniform N >= 3, power, arching of these):
  NumPy's SIMD log/exp and the C library's differ by a few ulp, so a q differs
  by δ <= c·u (u = 2^-24, c <= 8 through the normalisation by Σe).  Weight is
  conserved leg by leg, so the summed absolute perturbation of a row grows by at
  most 2(N-1)·δ·Σw per row: after H rows, relative to <w>, <= 16(N-1)·H·u, and
  twice that for quadratic observables: ``rtol = 32(N-1)·H·u`` (4.6e-5 for
  N = 5, H = 12), with the same absolute floors.  A histogram count can then
  differ only for a u within that distance of a bin edge (expected ~0.02
  samples per scene here): at most 2 samples may move to a neighbouring bin.
"""
import math
import os

import numpy as np
import pytest

warp = pytest.importorskip("warp")

# "cpu" here and in CI; the GPU session (benchmarks/gpu_run.sh) runs this file with
# GRAINSTRESS_WARP_TEST_DEVICE=cuda (its Warp bundle has no CPU compiler)
DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")

import grainstress  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.models.q.warp import kernel as wq  # noqa: E402
from grainstress.models.q.warp import tile  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402
from grainstress.testing.equivalence import assert_equivalent  # noqa: E402

from tests.helpers.equivalence import histogram_counts_match, moment_floors  # noqa: E402  (same directory)

U32 = 2.0 ** -24
HIST = ("hist_counts", "hist_under", "hist_over", "hist_density")


def scene(width, height, legs, q, boundary="periodic", precision="float64", realisations=100, batch=64,
          overload=None, depths=None, response=True, corr=True, fields=False):
    depths = depths or [1, height // 2, height]
    observe = {"depths": depths, "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
               "outflow": boundary == "open", "fields": fields}
    if response:
        observe["response"] = {"depths": depths, "samples": 3}
    if corr:
        observe["correlation"] = {"max_lag": min(4, width // 2)}
    d = {"silo": {"width": width, "height": height, "boundary": boundary},
         "model": {"legs": legs, "q": q},
         "load": {"overload": overload or {"kind": "none"}},
         "ensemble": {"realisations": realisations, "seed": 11, "batch": batch},
         "observe": observe, "run": {"backend": "numpy", "precision": precision}}
    return grainstress.Scene.from_dict(d)


def tolerances(ref, width: int, rtol: float) -> dict:
    """atol per variable: rtol times the natural scale of each observable (see the module doc)."""
    prof = float(np.nanmax(np.abs(ref["profile_mean"].values))) if "profile_mean" in ref else 1.0
    c0 = float(np.nanmax(np.abs(ref["corr_mean"].values[:, 0]))) if "corr_mean" in ref else 1.0
    scale = {"profile": prof, "outflow": prof, "hist_u": 1.0, "response": 1.0, "centroid": width / 2,
             "centroid2": (width / 2) ** 2, "corr": c0, "corr_mean": math.sqrt(c0)}
    atol = {"correlation": rtol * c0, "response_samples": rtol, "field_w": rtol * prof, "field_g": rtol}
    for key, s in scale.items():
        if f"{key}_mean" in ref:
            atol.update(moment_floors(ref, key, rtol, s))
    return atol


def run_both(sc, monkeypatch, scheme="reg", strip_calls=2, chunk=None):
    one_body = scheme == "reg1"      # REG with one row body for both parities (even N, periodic)
    if one_body:
        monkeypatch.setattr(wq.QKernel, "reg_one_body", True)
        scheme = "reg"
    if scheme == "sweep":
        monkeypatch.setattr(wq.QKernel, "use_registers", False)
    if scheme in ("rows", "tile"):
        monkeypatch.setattr(wq.QKernel, "sweep_max_width", 0)
        monkeypatch.setattr(wq.QKernel, "rows_strip_calls", strip_calls)
    if chunk:
        monkeypatch.setattr(wq.QKernel, "max_rows_per_chunk", chunk)
    ref = grainstress.run(sc).dataset
    warp_sc = sc.replace(**{"run.backend": "warp", "run.device": DEVICE})
    spec = make_kernel(warp_sc).spec
    assert (spec.scheme, spec.one_body) == (scheme, one_body)
    out = grainstress.run(warp_sc).dataset
    assert (ref.attrs["backend"], out.attrs["backend"], out.attrs["device"]) == ("numpy", "warp", DEVICE)
    return ref, out


def check(ref, out, width, rtol, moved=0):
    """assert_equivalent with the absolute floors above; counts exact or within ``moved`` samples."""
    if "hist_counts" in ref:
        histogram_counts_match(ref, out, moved)
        keep = [v for v in HIST if v in ref]
        ref, out = ref.drop_vars(keep), out.drop_vars(keep)
    assert_equivalent(ref, out, rtol=rtol, atol=0.0, atol_by_var=tolerances(ref, width, rtol))


def rtol_f32(legs: int, height: int) -> float:
    return 32 * (legs - 1) * height * U32


# -- float64 --------------------------------------------------------------------------------------

@pytest.mark.parametrize("scheme", ["reg", "reg1", "sweep"])
def test_warp_f64_periodic_N2_uniform_matches_numpy(monkeypatch, scheme):
    sc = scene(16, 12, 2, {"family": "uniform"}, fields=True)
    ref, out = run_both(sc, monkeypatch, scheme)
    check(ref, out, 16, 1e-12)
    # batch-size invariance and run-to-run determinism: the same bits with batch 32
    again = grainstress.run(sc.replace(**{"run.backend": "warp", "run.device": DEVICE, "ensemble.batch": 32}))
    assert_equivalent(out, again.dataset, rtol=0.0, atol=0.0)


@pytest.mark.parametrize("scheme", ["reg", "sweep"])
def test_warp_f64_open_N3_uniform_random_overload_matches_numpy(monkeypatch, scheme):
    sc = scene(13, 10, 3, {"family": "uniform"}, boundary="open",
               overload={"kind": "random", "A0": 0.5, "mean": 1.0})
    ref, out = run_both(sc, monkeypatch, scheme)
    check(ref, out, 13, 1e-12)


@pytest.mark.parametrize("scheme", ["reg", "sweep"])
def test_warp_f64_periodic_N5_power_matches_numpy(monkeypatch, scheme):
    # W = 11 is not a multiple of the 2 columns of a float64 Philox call
    sc = scene(11, 9, 5, {"family": "power", "gamma": 0.5}, realisations=40, batch=32, corr=False)
    ref, out = run_both(sc, monkeypatch, scheme)
    check(ref, out, 11, 1e-12)


def test_warp_f64_rows_open_N5_bounded_uniform_overload_matches_numpy(monkeypatch):
    sc = scene(19, 10, 5, {"family": "bounded", "q_max": 0.4}, boundary="open",
               overload={"kind": "uniform", "B0": 2.0})
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip_calls=3, chunk=3)
    check(ref, out, 19, 1e-12)


def test_warp_f64_rows_periodic_N3_arching_bounded_matches_numpy(monkeypatch):
    # W = 17: the wrapped halo of the first/last strip straddles two Philox blocks
    sc = scene(17, 10, 3, {"family": "arching", "p_arch": 0.3, "base": {"family": "bounded", "q_max": 0.8}},
               fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip_calls=1, chunk=4)
    check(ref, out, 17, 1e-12)


def test_warp_f64_rows_open_N2_binary_point_overload_matches_numpy(monkeypatch):
    sc = scene(18, 12, 2, {"family": "binary"}, boundary="open",
               overload={"kind": "point", "column": 3, "magnitude": 2.5})
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip_calls=2, chunk=5)
    check(ref, out, 18, 1e-12)


@pytest.mark.parametrize("scheme", ["reg", "sweep"])
def test_warp_fixed_q_draws_no_random_number_and_matches_numpy(monkeypatch, scheme):
    sc = scene(12, 8, 3, {"family": "fixed"}, overload={"kind": "point", "column": 5, "magnitude": 3.0},
               realisations=40, batch=32)
    ref, out = run_both(sc, monkeypatch, scheme)
    check(ref, out, 12, 1e-12)
    warp_sc = sc.replace(**{"run.backend": "warp", "run.device": DEVICE})
    k = make_kernel(warp_sc, plan_from_scene(warp_sc))
    assert k.run_batch(0, 40).rng_calls == 0
    assert k.rng_calls == 0


def test_warp_rows_fixed_q_draws_no_random_number(monkeypatch):
    monkeypatch.setattr(wq.QKernel, "sweep_max_width", 0)
    monkeypatch.setattr(wq.QKernel, "rows_strip_calls", 2)
    sc = scene(10, 6, 2, {"family": "fixed"}, boundary="open", overload={"kind": "uniform", "B0": 1.5},
               realisations=40, batch=32, corr=False)
    ref = grainstress.run(sc).dataset
    warp_sc = sc.replace(**{"run.backend": "warp", "run.device": DEVICE})
    out = grainstress.run(warp_sc).dataset
    check(ref, out, 10, 1e-12)
    k = make_kernel(warp_sc, plan_from_scene(warp_sc))
    assert k.run_batch(0, 40).rng_calls == 0


# -- float32 --------------------------------------------------------------------------------------

@pytest.mark.parametrize("scheme", ["reg", "reg1", "sweep"])
def test_warp_f32_periodic_N2_uniform_matches_numpy_and_calls_philox_once_per_4_columns(monkeypatch, scheme):
    R, W, H = 100, 32, 40
    sc = scene(W, H, 2, {"family": "uniform"}, precision="float32", realisations=R, depths=[1, 20, H])
    ref, out = run_both(sc, monkeypatch, scheme)
    check(ref, out, W, 1e-12)
    warp_sc = sc.replace(**{"run.backend": "warp", "run.device": DEVICE})
    k = make_kernel(warp_sc, plan_from_scene(warp_sc))
    # one Philox call per block of 4 parents per row (N = 2 uniform: one draw per grain)
    assert k.run_batch(0, R).rng_calls == R * (H - 1) * (W // 4)


@pytest.mark.parametrize("scheme", ["reg", "sweep"])
def test_warp_f32_open_N3_uniform_matches_numpy_within_log_rounding(monkeypatch, scheme):
    sc = scene(15, 20, 3, {"family": "uniform"}, boundary="open", precision="float32")
    ref, out = run_both(sc, monkeypatch, scheme)
    check(ref, out, 15, rtol_f32(3, 20), moved=2)


def test_warp_f32_rows_periodic_N5_arching_power_random_overload_within_log_rounding(monkeypatch):
    # W = 21 is not a multiple of the 4 columns of a float32 Philox call
    sc = scene(21, 12, 5, {"family": "arching", "p_arch": 0.25, "base": {"family": "power", "gamma": 1.5}},
               precision="float32", overload={"kind": "random", "A0": 0.4, "mean": 0.5})
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip_calls=1, chunk=4)
    check(ref, out, 21, rtol_f32(5, 12), moved=2)


def test_warp_f32_rows_open_N2_arching_uniform_matches_numpy(monkeypatch):
    sc = scene(20, 14, 2, {"family": "arching", "p_arch": 0.4, "base": {"family": "uniform"}},
               boundary="open", precision="float32", overload={"kind": "point", "column": 0, "magnitude": 4.0},
               fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip_calls=2, chunk=6)
    check(ref, out, 20, 1e-12)


@pytest.mark.parametrize("scheme", ["reg", "reg1", "tile"])
def test_warp_philox7_matches_numpy_and_draws_other_numbers(monkeypatch, scheme):
    # run.rng = "philox4x32-7": same counters and word maps, seven rounds; float32 N = 2 uniform has no
    # log/exp, so the arithmetic is exact IEEE in the reference's order (1e-12 from the statistics sums)
    sc = scene(24, 12, 2, {"family": "uniform"}, precision="float32", realisations=70, batch=64,
               overload={"kind": "random", "A0": 0.3, "mean": 1.0}).replace(**{"run.rng": "philox4x32-7"})
    ref, out = run_both(sc, monkeypatch, scheme, strip_calls=2)
    check(ref, out, 24, 1e-12)
    ten = grainstress.run(sc.replace(**{"run.rng": "philox4x32-10"})).dataset
    assert not np.array_equal(ten["profile_m2"].values, ref["profile_m2"].values)



# -- TILE: T rows per launch from a window in registers (models/q/warp/tile.py) ----------------------

def tile_vs_rows(sc, monkeypatch, strip_calls, chunk=None):
    """The TILE run, checked against NumPy by the caller, and the ROWS run of the same strips."""
    ref, out = run_both(sc, monkeypatch, "tile", strip_calls=strip_calls, chunk=chunk)
    monkeypatch.setattr(wq.QKernel, "use_registers", False)
    rows = grainstress.run(sc.replace(**{"run.backend": "warp", "run.device": DEVICE})).dataset
    return ref, out, rows


@pytest.mark.parametrize("boundary", ["periodic", "open"])
def test_warp_tile_f64_N3_matches_numpy_and_rows_bit_for_bit(monkeypatch, boundary):
    # S = 8 columns, T = 3 rows per launch (halos of 4 = the light cone of N = 3 over 3 rows), chunks of 5
    # rows (launches of 3 + 1 + 1: every launch an odd number of rows); random overload, response, outflow
    sc = scene(48, 17, 3, {"family": "bounded", "q_max": 0.6}, boundary=boundary, realisations=40, batch=32,
               overload={"kind": "random", "A0": 0.5, "mean": 1.0})
    ref, out, rows = tile_vs_rows(sc, monkeypatch, strip_calls=4, chunk=5)
    check(ref, out, 48, 1e-12)
    # the same per-strip sums in the same order as ROWS: the same bits
    assert_equivalent(rows, out, rtol=0.0, atol=0.0)


def test_warp_tile_f32_N2_fifteen_rows_per_launch_matches_numpy(monkeypatch):
    # the production geometry: S = 32 (QKernel.tile_strip), T = 15, halos 8 + 8; open sides (outflow),
    # N = 2 binary (no log/exp: exact IEEE arithmetic in the reference's order); ROWS with the same
    # 32-column strips (8 Philox blocks) gives the same bits
    sc = scene(128, 40, 2, {"family": "binary"}, boundary="open", precision="float32", realisations=40,
               batch=32, response=False)
    assert wq.QKernel.tile_strip("float32") == 32
    ref, out, rows = tile_vs_rows(sc, monkeypatch, strip_calls=8)
    assert tile.geometry("float32", 128, 2, False, 32) == tile.Geometry(S=32, T=15, hL=8, hR=8)
    check(ref, out, 128, 1e-12)
    assert_equivalent(rows, out, rtol=0.0, atol=0.0)


@pytest.mark.parametrize("rows_per_launch", [7, 3])
def test_warp_tile_fewer_rows_per_launch_same_bits(monkeypatch, rows_per_launch):
    # T is the halo/launch trade-off only (QKernel.tile_rows_per_launch): with 7 or 3 rows per launch the
    # halos shrink to 4 + 4 (the same per-strip sums in the same order), so every output is bit for bit the
    # T = 15 run's; uniform q (the benchmark's), open sides with the response and outflow, chunks of 11 rows
    sc = scene(128, 40, 2, {"family": "uniform"}, boundary="open", precision="float32", realisations=40,
               batch=32)
    monkeypatch.setattr(wq.QKernel, "tile_rows_per_launch", 15)
    _, t15 = run_both(sc, monkeypatch, "tile", strip_calls=8, chunk=11)
    monkeypatch.setattr(wq.QKernel, "tile_rows_per_launch", rows_per_launch)
    k = make_kernel(sc.replace(**{"run.backend": "warp", "run.device": DEVICE}))
    assert tile.geometry_of(k.spec) == tile.Geometry(S=32, T=rows_per_launch, hL=4, hR=4)
    out = grainstress.run(sc.replace(**{"run.backend": "warp", "run.device": DEVICE})).dataset
    assert_equivalent(t15, out, rtol=0.0, atol=0.0)


def test_tile_takes_seven_rows_per_launch_with_a_response(monkeypatch):
    # the default choice (QKernel.tile_rows_with_response): fewer rows where the response's window spills
    monkeypatch.setattr(wq.QKernel, "sweep_max_width", 0)
    rows = {}
    for response in (True, False):
        sc = scene(128, 20, 2, {"family": "uniform"}, precision="float32", realisations=32, batch=32,
                   response=response).replace(**{"run.backend": "warp", "run.device": DEVICE})
        spec = make_kernel(sc).spec
        assert spec.scheme == "tile"
        rows[response] = tile.geometry_of(spec).T
    assert rows == {True: wq.QKernel.tile_rows_with_response, False: tile.ROWS_PER_LAUNCH} == {True: 7, False: 15}


def test_tile_rows_per_launch_must_be_odd():
    with pytest.raises(ValueError, match="must be odd"):
        tile.geometry("float32", 128, 2, False, 32, rows=8)


def test_warp_tile_f32_periodic_N5_power_within_log_rounding(monkeypatch):
    # N = 5: the cone grows by 2 columns per side and row, so T drops to 1 for S = 16 (halos 4 + 4)
    sc = scene(32, 12, 5, {"family": "power", "gamma": 1.5}, precision="float32", realisations=40, batch=32)
    ref, out, rows = tile_vs_rows(sc, monkeypatch, strip_calls=4)
    check(ref, out, 32, rtol_f32(5, 12), moved=2)
    assert_equivalent(rows, out, rtol=0.0, atol=0.0)


@pytest.mark.parametrize("legs", [2, 3, 4, 5])
def test_may_lose_is_exactly_the_parents_with_a_leg_beyond_a_side(legs):
    # the static filter of the outflow counter (REG, TILE) against a direct count over both row parities
    from grainstress.formulae import lattice
    from grainstress.models.q.warp.site import may_lose

    W = 16
    for p in range(W):
        beyond = any(not 0 <= p + lattice.leg_offset(k, legs, t) < W for k in range(legs) for t in (0, 1))
        assert may_lose(legs, W, p) == beyond, (legs, p)
