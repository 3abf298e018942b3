"""The band-limited noise (law ``band``, antithetic pairs) on Warp reproduces the NumPy reference.

Each case runs one small band scene (M = 3 modes across W = 24..26 columns, noise blocks of 3 rows, 12
rows, 70 realisations in batches of 32: a short last batch and granule) on ``numpy`` and on ``warp``
(the CPU device here; GRAINSTRESS_WARP_TEST_DEVICE=cuda on a GPU) with the response, the σzz/σxz
histograms, the profile and the correlation observed, and compares ``res.dataset`` with
:func:`grainstress.testing.equivalence.assert_equivalent` through the floors and the histogram rule of
``test_warp_equivalence.py`` (its ``check``).  One Warp module per case (three in all; the file takes
about 20 s on a 2-core CPU with an empty kernel cache):

* float64, periodic, antithetic, the random symmetric model, the SWEEP scheme (what a float64 row of
  24 columns with a response runs; the coeff1 scene, W = 128, runs it too), with its Philox call count;
* float32, open sides, no antithetic pairs, de Gennes with a band η beside a uniform η' (a band draw
  and a per-grain draw in one words matrix), the REG scheme (what a narrow float32 silo runs);
* float64, periodic, antithetic, the double-scalar preset (two band noises, each shared by two
  coefficients), the ROWS scheme (what wide silos run) forced with 8-column strips on W = 26 (a short
  last strip, wrapped halos) and 4-row chunks, the full fields kept.

Tolerances (|warp - numpy| <= atol + rtol·|numpy|):

* float64: ``rtol = 1e-12`` with the absolute floors rtol·S of ``test_warp_equivalence`` (S the natural
  scale of each observable), and histogram counts exact.  The phases are the same Philox uniforms
  (same counters and keys), the phase table (n x mod W)/W the same integers and one float64 division,
  and the mode sum, the noise and the emission the same IEEE operations in the same order (FMA
  contraction off); only ``cos`` may differ (NumPy's vs the C library's, <= 1 ulp each), so a
  coefficient moves by δ <= (σ√(2M) + 2)·ε ~ 1e-15 (ε = 2^-53) and, by the bound of ``test_warp_equivalence``
  (no amplification, |λ| <= 1), a result by <= 2·δ·(1 + τ/a·c_max)·H ~ 1e-13 relative, below rtol;
  the statistics sums differ in order (pairwise vs sequential): n·eps for n <= 70·26 terms, also below.
  Measured (CPU): the profile, the response R and R_s and the kept fields agree bit for bit; the
  largest difference of any variable is 1e-4 of its bound (sums of cancelling terms, e.g. a(x)).
* float32: ``rtol = 64·H·u`` (u = 2^-24; 4.6e-5 for H = 12), as for the float32 transcendental laws of
  ``test_warp_equivalence``: NumPy's SIMD float32 ``cos`` and the C library's (or CUDA's) differ by a few
  ulp, so a mode moves by <= 3u, the noise by <= σ√(2M)·3u < 8u, and the bound 2·8u·(1 + τ/a·c_max)·H
  with τ/a·c_max <= 3 (twice for quadratic observables) is 64·H·u.  A count can then change only for a
  site within that distance of a bin edge: at most 2 samples may move to a neighbouring bin, and a σxz
  fraction by at most 2/W.  Measured (CPU): no sample moved; R within 1.7e-9 (of 1), <σzz> within
  2.4e-8 (of 10), the largest difference of any variable 6e-4 of its bound.

Taichi runs it too (against NumPy: ``test_band_noise_taichi.py``): the registry resolves a band scene on
every backend, and ``auto`` on a CPU picks Taichi.
"""
import numpy as np
import pytest

warp = pytest.importorskip("warp")

from grainstress.models.registry import resolve  # noqa: E402

from tests.models.tensorial.test_warp_equivalence import (  # noqa: E402
    DEVICE, check, rtol_f32, run_both, scene, warp_kernel)

H, R, BATCH, M, BLOCK = 12, 70, 32, 3, 3
BAND = {"distribution": "band", "modes": M}


def band_scene(model, width, boundary="periodic", precision="float64", **kw):
    return scene({"corr_rows": BLOCK, **model}, width, H, boundary=boundary, precision=precision,
                 realisations=R, batch=BATCH, **kw)


def test_f64_periodic_antithetic_random_symmetric_sweep(monkeypatch):
    model = {"kind": "random_symmetric", "c0": 0.7, "sigma": 0.2, "tan_psi": 1.5, "antithetic": True, **BAND}
    sc = band_scene(model, 24)
    ref, out = run_both(sc, monkeypatch, scheme="sweep")   # auto would take REG (192 words of row state)
    k = warp_kernel(sc)
    assert k.spec.scheme == "sweep" and k.spec.band == ((0, M),) and k.spec.draws == ()
    check(ref, out, 24, 1e-12)
    # the response's exact rows: the same noise, so within a few ulp
    np.testing.assert_allclose(out["response_mean"].values, ref["response_mean"].values, rtol=0, atol=1e-14)
    # one thread per realisation: ceil(M/K) = 2 Philox calls for the phases on the first row of each block
    # of BLOCK rows (rows 0, 3, 6, 9 of the H - 1 emitting rows; the others read the cached field), none else
    assert k.run_batch(0, R).rng_calls == R * -(-(H - 1) // BLOCK) * 2


def test_f32_open_de_gennes_band_beside_uniform_reg(monkeypatch):
    model = {"kind": "de_gennes", "tan_psi": 1.2,
             "eta": {"kind": "random", "mean": 0.5, "sigma": 0.25, **BAND},
             "eta_prime": {"kind": "random", "mean": 1.0, "sigma": 0.2}}
    sc = band_scene(model, 24, boundary="open", precision="float32")
    ref, out = run_both(sc, monkeypatch)
    k = warp_kernel(sc)
    assert k.spec.scheme == "reg" and k.spec.band == ((0, M),) and k.spec.draws == (2,)
    check(ref, out, 24, rtol_f32(H), moved=2)


def test_f64_rows_periodic_antithetic_double_scalar_two_shared_band_noises(monkeypatch):
    model = {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.15, "sigma2": 0.2, "tan_psi": 1.2,
             "antithetic": True, **BAND}
    sc = band_scene(model, 26, fields=True)
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip=8, chunk=4)
    k = warp_kernel(sc)
    assert k.spec.scheme == "rows" and k.spec.band == ((2, M), (4, M)) and k.spec.draws == ()
    check(ref, out, 26, 1e-12)
    np.testing.assert_allclose(out["field_w"].values, ref["field_w"].values, rtol=1e-13, atol=0)


def test_f64_rows_open_gpu_layout_band_cache_over_blocks(monkeypatch):
    """ROWS on open sides in the GPU layout: the band field is computed on each block's first row and read
    back (halo columns from the neighbouring strips) on the block's other rows; the same numbers as the
    reference, and one set of phase calls per strip and block."""
    model = {"kind": "random_symmetric", "c0": 0.7, "sigma": 0.2, "tan_psi": 1.5, **BAND}
    sc = band_scene(model, 28, boundary="open")
    ref, out = run_both(sc, monkeypatch, scheme="rows", strip=8, chunk=5, gpu_layout=True)
    k = warp_kernel(sc)
    assert k.spec.scheme == "rows" and k.spec.coalesced and k.spec.nstrips == 4
    check(ref, out, 28, 1e-12)
    np.testing.assert_allclose(out["response_mean"].values, ref["response_mean"].values, rtol=0, atol=1e-14)
    assert k.run_batch(0, R).rng_calls == R * k.spec.nstrips * -(-(H - 1) // BLOCK) * 2


def test_every_backend_accepts_a_band_scene():
    pytest.importorskip("taichi")
    model = {"kind": "random_symmetric", "c0": 0.7, "sigma": 0.2, **BAND}
    sc = band_scene(model, 24)
    assert resolve(sc.replace(**{"run.backend": "taichi", "run.device": "cpu"})) == ("taichi", "cpu")
    # auto on this CPU: Taichi (the fastest CPU backend) is no longer passed over
    assert resolve(sc.replace(**{"run.backend": "auto", "run.device": "cpu"}))[0] == "taichi"
    assert resolve(sc.replace(**{"run.backend": "warp", "run.device": DEVICE})) == ("warp", DEVICE)
    assert resolve(sc.replace(**{"run.backend": "numpy"}))[0] == "numpy"
