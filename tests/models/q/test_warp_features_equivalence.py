"""The Warp backend reproduces the NumPy reference on the section 2.5 effects, observable by observable.

Effects: ``reflecting`` and ``absorbing`` silo walls (the weight the absorbing walls
carry per row is the ``outflow`` observable), the sandpile (eq. ``eps``: grains, and
their weight, only inside |x| <= c·(t + cap)), Edwards' biased model (eq. ``epe``:
q± = (1 ± v)/2, v = V0·sign(x) + noise·(2u - 1)) and the pressure profile w(x) at the
pressure depths (``pressure``, shape (depths, width)).  Each case runs one small scene
on ``numpy`` and on ``warp`` (``GRAINSTRESS_WARP_TEST_DEVICE``, default ``cpu``) and
compares ``res.dataset`` with :func:`grainstress.testing.equivalence.assert_equivalent`;
both kernel schemes are run (``sweep``: a thread per realisation; ``rows``: a thread per
strip of columns, forced on narrow silos with tiny strips and short row chunks so that
strip halos and chunk cuts fall next to the walls and the pile edges), in float32 and
float64, with batches that do not divide the ensemble (70 realisations in batches of 32).

Tolerances (|warp - numpy| <= atol + rtol·|numpy|, element-wise), as in
``test_warp_equivalence.py``:

* every case here but one uses families without log/exp (N = 2 uniform, binary,
  fixed, the bias): each effect adds IEEE operations identical to the reference's, in
  its order (the pile test |x| <= c·(t + cap) + 1e-9 in float64 on both; the bias
  V0·sign(x), + noise·(2u - 1), (1 - v)/2 in the state precision; a reflected leg is
  added to the edge child after that child's in-lattice leg, as one sum over the
  leaving parents in increasing column; for N <= 3 that sum has one term, as NumPy's),
  so the state has the same bits in float32 and float64, and the only differences are
  the order of the float64 statistics sums: ``rtol = 1e-12`` (>= n·eps for the n <=
  32·W terms of a granule sum), with absolute floors rtol·S (means, sems), rtol·S²
  (variances), rtol·S²·n (M2) for results that are cancellations, S the natural scale
  of the observable (:func:`test_warp_equivalence.tolerances`; the pressure profile has
  the scale of the weight, max <w>).  Histogram counts are exact.
* float32 N = 3 uniform (log): a q differs by <= 8u (u = 2^-24) between NumPy's SIMD
  log and the C library's; walls neither create nor amplify weight (a reflected amount
  is moved, not scaled), so the bound 32(N-1)·H·u of ``test_warp_equivalence.py``
  holds unchanged, with at most 2 samples moving histogram bin.
"""
import functools
import os

import numpy as np
import pytest

warp = pytest.importorskip("warp")

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")

import grainstress  # noqa: E402
from grainstress.models import registry  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.models.q.warp import kernels as wk  # noqa: E402
from grainstress.models.q.warp import kernel as wq  # noqa: E402
from grainstress.models.q.warp.spec import REG, ROWS, SWEEP, make_spec  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402


from tests.helpers.equivalence import FEATURE_BATCH, FEATURE_R, check_pressure_floors  # noqa: E402
from tests.helpers.equivalence import BIAS_CASES, REFLECTING_CASES, SANDPILE_CASES  # noqa: E402
from tests.helpers.equivalence import feature_scene, pile_weight_profile  # noqa: E402
from tests.models.q.test_warp_equivalence import rtol_f32  # noqa: E402  (same directory, no package)
from tests.models.q.test_warp_equivalence import check as check_core  # noqa: E402

R, BATCH = FEATURE_R, FEATURE_BATCH


scene = functools.partial(feature_scene, seed=23)   # the effect scenes of this module


def warp_scene(sc):
    return sc.replace(**{"run.backend": "warp", "run.device": DEVICE})


def run_both(sc, monkeypatch, scheme="sweep", strip_calls=1, chunk=3):
    """``scheme``: sweep, rows, or reg (the register scheme, for plans without emission effects)."""
    monkeypatch.setattr(wq.QKernel, "sweep_max_width", 0 if scheme == "rows" else 1024)
    monkeypatch.setattr(wq.QKernel, "use_registers", scheme == "reg")
    monkeypatch.setattr(wq.QKernel, "rows_strip_calls", strip_calls)
    monkeypatch.setattr(wq.QKernel, "max_rows_per_chunk", chunk if scheme == "rows" else None)
    ref = grainstress.run(sc).dataset
    out = grainstress.run(warp_scene(sc)).dataset
    assert (ref.attrs["backend"], out.attrs["backend"], out.attrs["device"]) == ("numpy", "warp", DEVICE)
    k = make_kernel(warp_scene(sc), plan_from_scene(warp_scene(sc)))
    assert k.spec.scheme == {"rows": ROWS, "sweep": SWEEP, "reg": REG}[scheme]
    return ref, out


def check(ref, out, width, rtol, moved=0):
    """``check`` of the core tests, and the pressure profile with the floors of the weight (S = max <w>,
    the scale of the profile: the summands are the same w): rtol·S, rtol·S², rtol·S²·n."""
    ref, out = check_pressure_floors(ref, out, rtol, float(np.nanmax(np.abs(ref["profile_mean"].values))))
    check_core(ref, out, width, rtol, moved=moved)


def check_pressure(ref, out, width, rtol):
    """The pressure profile exists on both, shape (pressure depths, width), and matches (``check``)."""
    assert ref["pressure_mean"].shape == out["pressure_mean"].shape == (3, width)
    check(ref, out, width, rtol)


# -- walls ----------------------------------------------------------------------------------------

def test_warp_reflecting_walls_N2_N3_match_numpy_and_conserve_weight(monkeypatch):
    """Reflecting walls × N = 2 (staggered: the edge legs alternate sides with the row parity) and
    N = 3 (both edges every row), float64 and float32, with the response channel reflected too;
    ROWS with strips of one Philox block, so that the edge strips' halos reach the walls."""
    for scheme, legs, q, prec, W, H in REFLECTING_CASES:
        sc = scene(W, H, legs, q, boundary="reflecting", precision=prec, fields=scheme == "sweep")
        ref, out = run_both(sc, monkeypatch, scheme)
        check(ref, out, W, 1e-12)
        # frictionless walls lose nothing: <w>(d) = d w_g, and the response keeps unit weight
        rt = 1e-12 if prec == "float64" else 1e-5
        np.testing.assert_allclose(out["profile_mean"].values, out["depth"].values, rtol=rt)
        np.testing.assert_allclose(out["response_mean"].sum("x").values, 1.0, rtol=rt)


def test_warp_f32_reflecting_N3_uniform_within_log_rounding(monkeypatch):
    sc = scene(15, 16, 3, {"family": "uniform"}, boundary="reflecting", precision="float32")
    ref, out = run_both(sc, monkeypatch, "rows", strip_calls=2, chunk=5)
    check(ref, out, 15, rtol_f32(3, 16), moved=2)


def test_warp_absorbing_walls_outflow_per_row_matches_numpy(monkeypatch):
    """Absorbing walls: the weight carried away per row (``outflow``, (depth - 1, side)) with N = 2, 3,
    on each scheme (absorbing walls are open sides: the register scheme runs them too)."""
    for scheme, legs, prec, W in (("sweep", 3, "float64", 13), ("rows", 2, "float32", 10),
                                  ("rows", 3, "float64", 13), ("reg", 2, "float64", 12)):
        sc = scene(W, 10, legs, {"family": "uniform"}, boundary="absorbing", precision=prec, pressure=True)
        ref, out = run_both(sc, monkeypatch, scheme)
        # every row loses weight to a wall (N = 2: the left one on even rows, the right one on odd rows)
        assert out["outflow_mean"].shape == (9, 2) and float(out["outflow_mean"].sum("side").min()) > 0
        check(ref, out, W, 1e-12)


# -- sandpile, bias, pressure ---------------------------------------------------------------------

def test_warp_sandpile_with_and_without_cap_and_pressure_matches_numpy(monkeypatch):
    """Eq. ``eps`` geometry: slope 40° (c = 1.19, edges between columns) without a cap, and 45° on a
    cap of 3 rows with N = 3, and off-centre; with a uniform top overload B0 on every column.
    Weight is conserved on the periodic silo, so W·<w>(d) = W·B0 + the grains of rows 0..d-1
    inside the pile (counted here from eq. ``eps`` directly)."""
    for scheme, legs, pile, prec, W, H in SANDPILE_CASES:
        sc = scene(W, H, legs, {"family": "uniform"}, pile=pile, precision=prec, pressure=True,
                   hist=False, overload={"kind": "uniform", "B0": 0.5})
        ref, out = run_both(sc, monkeypatch, scheme)
        check_pressure(ref, out, W, 1e-12)
        np.testing.assert_allclose(W * out["profile_mean"].values, pile_weight_profile(W, H, legs, pile, B0=0.5),
                                   rtol=1e-12 if prec == "float64" else 1e-5)


def test_warp_edwards_bias_on_sandpile_matches_numpy(monkeypatch):
    """Eq. ``epe`` on the pile: V0 sign(x) with noise (one draw per grain) in float64 and float32,
    and without noise (no draw at all: the kernel makes no Philox call)."""
    for scheme, bias, prec in BIAS_CASES:
        sc = scene(26, 12, 2, pile={"slope_deg": 45.0, "cap": 1}, bias=bias, precision=prec, pressure=True)
        ref, out = run_both(sc, monkeypatch, scheme)
        check_pressure(ref, out, 26, 1e-12)
        if "noise" not in bias:
            k = make_kernel(warp_scene(sc), plan_from_scene(warp_scene(sc)))
            assert k.run_batch(0, R).rng_calls == 0


def test_warp_pressure_profile_alone_matches_numpy_on_every_scheme(monkeypatch):
    """observe.pressure on a plain periodic silo (no emission effect), on every scheme; the
    chunks of rows are cut at the pressure depths (the stored row is read there)."""
    sc = scene(16, 9, 2, {"family": "uniform"}, precision="float32", pressure=True, response=False)
    for scheme in ("sweep", "rows", "reg"):
        ref, out = run_both(sc, monkeypatch, scheme, chunk=5)
        check_pressure(ref, out, 16, 1e-12)


# -- gate and specialisation ----------------------------------------------------------------------

def test_warp_feature_plans_are_accepted_and_plain_specs_carry_no_effect(monkeypatch):
    sc = warp_scene(scene(26, 12, 2, pile={"slope_deg": 45.0, "cap": 1}, bias={"V0": 0.3, "noise": 0.4},
                          pressure=True))
    assert registry.resolve(sc) == ("warp", DEVICE)
    plan = plan_from_scene(sc)
    k = make_kernel(sc, plan)
    assert k.spec.scheme == SWEEP and k.spec.draws == 1 and k.spec.pile and k.spec.bias and k.spec.pressure
    assert hasattr(k.k, "press")
    # the REG scheme has no emission effects: forcing it names what it lacks
    monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", "reg")
    with pytest.raises(ValueError, match="sandpile, Edwards bias"):
        make_kernel(sc, plan)
    monkeypatch.delenv("GRAINSTRESS_WARP_SCHEME")
    # a plain scene's spec has every effect off, so it compiles the code it compiled before them
    plain = plan_from_scene(warp_scene(scene(16, 8, 2)))
    s = make_spec(plain, SWEEP, 8)
    assert (s.reflect, s.pile, s.bias, s.pressure) == (False, (), (), False)
    assert not hasattr(wk.build(s), "press")
