"""The Taichi backend (CPU) reproduces the NumPy reference on the section 2.5 effects.

Effects: ``reflecting`` and ``absorbing`` silo walls (the weight the absorbing walls
carry per row is the ``outflow`` observable, (depth - 1, side)), the sandpile (eq.
``eps``: grains and their weight only inside |x| <= c·(t + cap)), Edwards' biased model
(eq. ``epe``: q± = (1 ± v)/2, v = V0·sign(x) + noise·(2u - 1), u draw 0 of stream 0) and
the pressure profile w(x) at the pressure depths (``pressure``, (depths, width)).
Each case runs one small scene with ``grainstress.run`` on ``numpy`` and on
``taichi``/``cpu`` and compares ``res.dataset`` with
:func:`grainstress.testing.equivalence.assert_equivalent`, for both kernel designs
(``sweep``: walls, pile and bias use its two-pass emit/gather step, not the register
window, which keeps serving plans without them; ``rows``), float32 and float64, and
70 realisations in batches of 32 (a short last batch and granule).

Tolerances, as in ``test_taichi_equivalence.py`` (|taichi - numpy| <= atol + rtol·|numpy|):

* families without log/exp (N = 2 uniform, binary, fixed with the bias), float32 and
  float64: each effect is the same IEEE operations as the reference's, in its order
  (:mod:`grainstress.formulae.pile`: the pile test in float64 on both; the bias in the
  state precision; an edge child adds, after its in-lattice leg k, the leg-k amounts
  that leave, summed in increasing parent column, one term for N <= 3 as in NumPy), so
  the state has the same bits and only the float64 statistics sums differ in order:
  ``rtol = 1e-12`` with absolute floors 1e-12·S, S² or n·S² (S the size of the
  summands, :func:`test_taichi_equivalence.scales`) for cancellations; histogram
  counts, response samples and full fields are exactly equal.
* float32 N = 3 uniform (log/exp): c32 = (N + 3)·2^-23·H for means, 2·c32 for quadratic
  observables; a reflecting wall moves weight without scaling it, so the ℓ1 argument
  of ``test_taichi_equivalence.py`` (the perturbation of a row never grows) holds; at
  most 3 values may change histogram bin.
"""
import functools

import numpy as np
import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.backends import select  # noqa: E402
from grainstress.models import registry  # noqa: E402
from grainstress.models.q.taichi import program as tprog  # noqa: E402
from grainstress.models.q.taichi.kernel import QKernel  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402


from tests.helpers.equivalence import FEATURE_BATCH, FEATURE_R, check_pressure_floors  # noqa: E402
from tests.helpers.equivalence import BIAS_CASES, REFLECTING_CASES, SANDPILE_CASES  # noqa: E402
from tests.helpers.equivalence import feature_scene, pile_weight_profile  # noqa: E402
from tests.models.q.test_taichi_equivalence import c32  # noqa: E402  (same directory, no package)
from tests.models.q.test_taichi_equivalence import check as check_core  # noqa: E402

R, BATCH = FEATURE_R, FEATURE_BATCH


scene = functools.partial(feature_scene, seed=29)   # the effect scenes of this module


def taichi_scene(sc):
    return sc.replace(**{"run.backend": "taichi", "run.device": "cpu"})


def run_both(sc, monkeypatch, design):
    monkeypatch.setattr(QKernel, "design_for", lambda self, nb: design)
    ref = grainstress.run(sc).dataset
    out = grainstress.run(taichi_scene(sc)).dataset
    assert (ref.attrs["backend"], out.attrs["backend"], out.attrs["device"]) == ("numpy", "taichi", "cpu")
    return ref, out


def check(ref, out, width, c, moved=0, exact_rows=True):
    """``check`` of the core tests, and the pressure profile with the floors of the weight: its S is
    the profile's (the summands are the same w), so atol = c·S, c·S², c·n·S² (module docstring)."""
    S = float(np.nanmax(np.abs(ref["profile_mean"].values)) + np.nanmax(np.sqrt(ref["profile_var"].values)))
    ref, out = check_pressure_floors(ref, out, c, S)
    check_core(ref, out, width, c, moved=moved, exact_rows=exact_rows)


def windowed(sc) -> bool:
    return tprog.program(plan_from_scene(taichi_scene(sc)), "cpu", "sweep").windowed


# -- walls ----------------------------------------------------------------------------------------

def test_taichi_reflecting_walls_N2_N3_match_numpy_and_conserve_weight(monkeypatch):
    """Reflecting walls × N = 2 (staggered) and N = 3, float64 and float32, response reflected too."""
    for design, legs, q, prec, W, H in REFLECTING_CASES:
        sc = scene(W, H, legs, q, boundary="reflecting", precision=prec, fields=design == "sweep")
        ref, out = run_both(sc, monkeypatch, design)
        # float64 log (N = 3 uniform): NumPy's SIMD log and the C library's may differ by one ulp
        check(ref, out, W, 1e-12, exact_rows=q["family"] != "uniform" or legs == 2)
        assert not windowed(sc)
        rt = 1e-12 if prec == "float64" else 1e-5
        np.testing.assert_allclose(out["profile_mean"].values, out["depth"].values, rtol=rt)
        np.testing.assert_allclose(out["response_mean"].sum("x").values, 1.0, rtol=rt)


def test_taichi_f32_reflecting_N3_uniform_within_log_rounding(monkeypatch):
    sc = scene(15, 16, 3, {"family": "uniform"}, boundary="reflecting", precision="float32")
    ref, out = run_both(sc, monkeypatch, "sweep")
    check(ref, out, 15, 2 * c32(3, 16), moved=3, exact_rows=False)


def test_taichi_absorbing_walls_outflow_per_row_matches_numpy(monkeypatch):
    """Absorbing walls carry weight away; ``outflow`` per row with N = 2, 3 (register window in sweep)."""
    for design, legs, prec, W in (("sweep", 3, "float64", 13), ("sweep", 2, "float32", 10),
                                  ("rows", 2, "float64", 12)):
        sc = scene(W, 10, legs, {"family": "uniform"}, boundary="absorbing", precision=prec, pressure=True)
        ref, out = run_both(sc, monkeypatch, design)
        assert out["outflow_mean"].shape == (9, 2) and float(out["outflow_mean"].sum("side").min()) > 0
        assert out["pressure_mean"].shape == (3, W)
        check(ref, out, W, 1e-12, exact_rows=legs == 2)
        assert windowed(sc)


# -- sandpile, bias, pressure ---------------------------------------------------------------------

def test_taichi_sandpile_with_and_without_cap_and_pressure_matches_numpy(monkeypatch):
    """Eq. ``eps``: slope 40° without a cap (N = 2), 45° on a cap of 3 rows (N = 3), off-centre
    on a cap of 2 in float32; uniform overload B0 = 0.5.  Weight is conserved on the periodic
    silo: W·<w>(d) = W·B0 + the grains of rows 0..d-1 inside the pile (counted from eq. ``eps``)."""
    for design, legs, pile, prec, W, H in SANDPILE_CASES:
        sc = scene(W, H, legs, {"family": "uniform"}, pile=pile, precision=prec, pressure=True,
                   hist=False, overload={"kind": "uniform", "B0": 0.5})
        ref, out = run_both(sc, monkeypatch, design)
        assert out["pressure_mean"].shape == (3, W)
        check(ref, out, W, 1e-12, exact_rows=legs == 2)
        np.testing.assert_allclose(W * out["profile_mean"].values, pile_weight_profile(W, H, legs, pile, B0=0.5),
                                   rtol=1e-12 if prec == "float64" else 1e-5)


def test_taichi_edwards_bias_on_sandpile_matches_numpy(monkeypatch):
    """Eq. ``epe`` on the pile, with noise (one draw per grain, float64 and float32) and without
    (no draw: no Philox call)."""
    for design, bias, prec in BIAS_CASES:
        sc = scene(26, 12, 2, pile={"slope_deg": 45.0, "cap": 1}, bias=bias, precision=prec, pressure=True)
        ref, out = run_both(sc, monkeypatch, design)
        assert out["pressure_mean"].shape == (3, 26)
        check(ref, out, 26, 1e-12)
        k = QKernel(plan_from_scene(taichi_scene(sc)), "cpu", design=design)
        calls = k.run_batch(0, R).rng_calls
        assert calls == (0 if "noise" not in bias else R * 11 * (-(-26 // (4 if prec == "float32" else 2))))


def test_taichi_feature_plans_are_accepted_and_auto_picks_taichi_on_cpu(monkeypatch):
    sc = scene(26, 12, 2, pile={"slope_deg": 45.0}, bias={"V0": 0.3}, pressure=True)
    monkeypatch.setattr(select, "cuda_present", lambda: False)
    assert registry.resolve(taichi_scene(sc)) == ("taichi", "cpu")
    assert registry.resolve(sc.replace(**{"run.backend": "auto", "run.device": "auto"})) == \
        (select.FASTEST_CPU, "cpu")
    monkeypatch.setattr(select, "cuda_present", lambda: True)
    assert registry.resolve(sc.replace(**{"run.backend": "auto", "run.device": "auto"})) == ("warp", "cuda")
    # a backend that lacks an effect is refused, naming the scene key
    monkeypatch.setitem(registry.MODELS["q"].features, "taichi", set(registry.MODELS["q"].feature_keys) - {"Edwards bias"})
    with pytest.raises(ValueError, match=r"'taichi' does not implement model.bias; use one of numpy, warp"):
        registry.resolve(taichi_scene(sc))
    assert registry.resolve(sc.replace(**{"run.backend": "auto", "run.device": "cpu"}))[0] != "taichi"
