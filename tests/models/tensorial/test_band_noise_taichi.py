"""The band-limited noise (law ``band``, antithetic pairs) on Taichi (CPU) reproduces the NumPy reference.

The cases mirror ``test_band_noise_warp.py``: small band scenes (M = 3 modes across W = 24..26 columns,
noise blocks of 3 rows, 70 realisations in batches of 32: a short last batch and a short last granule)
run with ``grainstress.run`` on ``numpy`` and on ``taichi``/``cpu`` with the response, the σzz/σxz
histograms, the profile and the correlation observed; ``res.dataset`` is compared with
:func:`grainstress.testing.equivalence.assert_equivalent` through the floors and the histogram rule of
``test_taichi_equivalence.py`` (its ``check``):

* float64, periodic, antithetic, the random symmetric model (H = 12), the sweep design (what a narrow
  silo runs), with its Philox call count;
* float32, open sides, no antithetic pairs, de Gennes with a band η beside a uniform η' (a band draw and
  a per-noise-column draw in one row step; H = 6, as the float32 libm cases of ``test_taichi_equivalence``);
* float64, periodic, antithetic, the double-scalar preset (two band noises, each shared by two
  coefficients, H = 12) on the rows design, in chunks of 4 rows (across the 3-row noise blocks), the full
  fields kept;
* the sweep, the rows design and the CUDA sweep's layout (realisation index last) give the same bits and
  the same Philox call counts on the float32 and double-scalar scenes.

Tolerances (|taichi - numpy| <= atol + rtol·|numpy|, the bound of ``test_taichi_equivalence`` with the
band law's ν): the phases are the same Philox uniforms (same counters and keys, the antithetic shift the
same formula), the phase table (n x mod W)/W the same integers and one float64 division rounded to the
run's precision, the mode sum, the noise and the emission the same IEEE operations in the same order
(``fast_math=False``); only ``cos`` may differ (NumPy's SIMD libm vs LLVM's, by one ulp, <= 2u for a value
<= 1; u = 2^-24 or 2^-53).  The mode sum then differs by <= 2uM from the cosines plus one ulp of a partial
sum (<= 2uM) per addition, <= 2uM²; the noise v = σ√(2/M)·Σ by <= 2u(σ√2·M^(3/2) + 1); a coefficient
mean·(1 + v) by that over 1 - σ√(2M), plus 4u, relative (for μ = scale·v of the double-scalar preset:
relative to its extreme |μ|): <= 19u for M = 3 and σ√(2M) <= 0.61 here, i.e. ν = 10 units of 2u
(``NU``; the gaussian and angle laws' ν is 4).  That propagates as in ``test_taichi_equivalence``: after H
rows c = ν·2u·H·Λ^H (Λ its per-row gain, :func:`gain`); float64 ``rtol = max(1e-12, c)`` (the summation
order of the statistics) with the absolute floors rtol·S and the histogram counts exact; float32
``rtol = 2c`` (quadratic observables; ~1.3e-3 at H = 6) with at most 3 values moving bin, the kept rows
within the same bound.  Measured (CPU): in float64 no value moved bin, the largest difference of any
variable 9e-6 of its bound (1.8e-15 absolute, on peak positions of size 5), the response samples and kept
fields bit for bit; in float32 no value moved bin, the largest difference of any variable 4e-6 of its
bound, the response samples within 1.5e-8 (of 1): the Λ^H bound is loose.
"""
import numpy as np
import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.models.registry import plan_from_scene, resolve  # noqa: E402
from grainstress.models.tensorial.taichi.kernel import TKernel  # noqa: E402
from tests.helpers.equivalence import same_bits  # noqa: E402
from tests.models.tensorial.test_taichi_equivalence import check, gain, on_taichi, run_both, scene  # noqa: E402

R, BATCH, M, BLOCK = 70, 32, 3, 3
BAND = {"distribution": "band", "modes": M}
SYMMETRIC = {"kind": "random_symmetric", "c0": 0.7, "sigma": 0.2, "tan_psi": 1.5, "antithetic": True, **BAND}
BESIDE_UNIFORM = {"kind": "de_gennes", "tan_psi": 1.2,
                  "eta": {"kind": "random", "mean": 0.5, "sigma": 0.25, **BAND},
                  "eta_prime": {"kind": "random", "mean": 1.0, "sigma": 0.2}}
DOUBLE = {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.15, "sigma2": 0.2, "tan_psi": 1.2, "antithetic": True,
          **BAND}


NU = 10     # the band law's libm bound on a coefficient, in units of 2u (module docstring)


def bound(sc) -> float:
    """c = ν·2u·H·Λ^H: float64 rtol max(1e-12, c), float32 rtol 2c (module docstring)."""
    H, single = sc.silo.height, sc.run.precision == "float32"
    c = NU * 2.0 ** (-23 if single else -52) * H * gain(sc) ** H
    return 2 * c if single else max(1e-12, c)


def band_scene(model, width, height=12, boundary="periodic", precision="float64", **kw):
    return scene({"corr_rows": BLOCK, **model}, width, height, boundary=boundary, precision=precision,
                 realisations=R, batch=BATCH, **kw)


def kernel(sc, **kw):
    return TKernel(plan_from_scene(on_taichi(sc)), "cpu", **kw)


def test_f64_periodic_antithetic_random_symmetric_sweep():
    sc = band_scene(SYMMETRIC, 24)
    k = kernel(sc)
    assert k.design_for(BATCH) == "sweep" and k.spec.band == ((0, M),) and k.spec.noise_draws == ()
    ref, out = run_both(sc)
    check(ref, out, 24, bound(sc), exact_rows=False)
    np.testing.assert_allclose(out["response_mean"].values, ref["response_mean"].values, rtol=0, atol=1e-14)
    # ceil(M/K) = 2 Philox calls for the phases per realisation and block of rows (rows 0, 3, 6, 9 of 0..10)
    assert k.run_batch(0, R).rng_calls == R * 4 * 2


def test_f32_open_de_gennes_band_beside_uniform():
    sc = band_scene(BESIDE_UNIFORM, 24, height=6, boundary="open", precision="float32")
    k = kernel(sc)
    assert k.spec.band == ((0, M),) and k.spec.noise_draws == (2,) and k.spec.NCB == 3
    assert bound(sc) < 2e-3
    ref, out = run_both(sc)
    check(ref, out, 24, bound(sc), moved=3, exact_rows=False)
    # blocks of rows 0, 3: one call for the 3 phases, 6 for the 24 columns of η' (K = 4)
    assert k.run_batch(0, R).rng_calls == R * 2 * (1 + 6)


def test_f64_rows_design_chunks_double_scalar_two_shared_band_noises(monkeypatch):
    from grainstress.models.tensorial.taichi import kernel as tmod
    sc = band_scene(DOUBLE, 26, fields=True)
    k = kernel(sc)
    assert k.spec.band == ((2, M), (4, M)) and k.spec.noise_draws == () and k.spec.NCB == 6
    monkeypatch.setattr(TKernel, "design_for", lambda self, nb: "rows")
    monkeypatch.setattr(tmod, "PARTIAL_BUDGET_BYTES", 4 * BATCH * k.spec.NPR * 8)     # 4-row chunks
    ref, out = run_both(sc)
    check(ref, out, 26, bound(sc), exact_rows=False)
    np.testing.assert_allclose(out["field_w"].values, ref["field_w"].values, rtol=1e-13, atol=0)
    rows = kernel(sc)
    rows.run_batch(0, BATCH)
    assert rows._buf.rows_per_chunk == 4


@pytest.mark.parametrize("case", ["f32_beside_uniform", "f64_double_scalar"])
def test_designs_and_b_last_layout_give_the_same_bits(case):
    sc = (band_scene(BESIDE_UNIFORM, 24, height=6, boundary="open", precision="float32") if case.startswith("f32")
          else band_scene(DOUBLE, 26))
    sweep = kernel(sc, design="sweep").run_batch(0, 40)
    rows = kernel(sc, design="rows").run_batch(0, 40)
    same_bits(sweep, rows)
    assert sweep.rng_calls == rows.rng_calls > 0
    same_bits(sweep, kernel(sc, design="sweep", b_last=True).run_batch(0, 40))


def test_registry_resolves_a_band_scene_on_taichi():
    """``band-limited noise`` is in the Taichi feature set: a band scene resolves on Taichi, and ``auto`` on
    a CPU picks it (the CLI run: ``test_band_noise.py``)."""
    sc = band_scene(SYMMETRIC, 24)
    assert resolve(on_taichi(sc)) == ("taichi", "cpu")
    assert resolve(sc.replace(**{"run.backend": "auto", "run.device": "cpu"}))[0] == "taichi"
    res = grainstress.run(on_taichi(sc.replace(**{"ensemble.realisations": 8})))
    assert (res.dataset.attrs["backend"], res.dataset.attrs["device"]) == ("taichi", "cpu")
