"""``model.q.sampler = "spacings"``: the flat simplex from the gaps of N - 1 sorted uniforms.

The N - 1 gaps of N - 1 sorted uniforms on [0, 1], with the remainder, are Dirichlet(1, ..., 1): the law
of the default sampler's normalised exponentials, from one draw fewer and no logarithm
(:func:`grainstress.formulae.qsplit.spacing`).  Checked here:

* the law: every q_k (the remainder too) has the Beta(1, N - 1) mean 1/N and variance
  (N - 1)/(N²(N + 1)), and the pairs their covariance -1/(N²(N + 1)), within 5 standard errors from
  the sample's own spread (2^18 grains drawn from Philox as the kernels draw them);
* the bounded family's mixture keeps every q_k in [(1 - λ)/N, q_max] exactly;
* weight conservation to rounding on both lattices (the bound of ``test_conservation``);
* Warp and Taichi (CPU) reproduce the NumPy reference bit for bit in float64 (no logarithm, so the
  state is the same bits on CUDA too), in 2+1 D and in the 2D q-model with N = 3, and the stream is
  not the default sampler's;
* N = 2 draws q_0 = u under either sampler (the same bits); a bad sampler is refused with its key.

``GRAINSTRESS_WARP_TEST_DEVICE=cuda`` runs the Warp cases on CUDA (the same bits are asserted there).
"""
import os

import numpy as np
import pytest

import grainstress
from grainstress.backends.numpy.prims import namespace
from grainstress.backends.numpy.rng import row_uniforms
from grainstress.formulae import qsplit
from grainstress.formulae.bind import bind_modules
from grainstress.models.qfamily import numpy as qn
from grainstress.models.qfamily.plan import QFamily
from grainstress.models.registry import make_kernel
from tests.models.q3d.equivalence import check
from tests.models.q3d.helpers import scene

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")


def device_of(backend: str) -> str:
    return DEVICE if backend == "warp" else "cpu"

SPACINGS = {"family": "uniform", "sampler": "spacings"}


def numpy_formulae():
    """The qsplit formulae as the NumPy reference binds them (float64)."""
    return bind_modules([qsplit], namespace("float64"))


def philox_uniforms(draws: int, n: int) -> np.ndarray:
    """(draws, n) float64 uniforms of the reference's Philox keying: one row of n grains, 1 realisation."""
    return np.stack([row_uniforms(11, np.array([0]), 0, n, d, 0, "float64")[0] for d in range(draws)])


@pytest.mark.parametrize("N", [3, 4, 6])
def test_the_gaps_are_flat_on_the_simplex(N):
    fam = QFamily("uniform", N, sampler="spacings")
    assert fam.draws == N - 1 and fam.spacings
    n = 1 << 18
    u = philox_uniforms(fam.draws, n)
    q = np.array(qn.fractions(fam, numpy_formulae(), np.float64, lambda d: u[d]))
    q = np.vstack([q, 1.0 - q.sum(axis=0)])                        # the last leg: the remainder
    assert q.min() >= 0.0
    mean, var = 1.0 / N, (N - 1) / (N * N * (N + 1))
    for k in range(N):
        x = q[k]
        assert abs(x.mean() - mean) < 5 * x.std() / np.sqrt(n), (k, x.mean())
        d2 = (x - x.mean()) ** 2
        assert abs(d2.mean() - var) < 5 * d2.std() / np.sqrt(n), (k, d2.mean())
    c = (q[0] - q[0].mean()) * (q[1] - q[1].mean())
    assert abs(c.mean() + 1.0 / (N * N * (N + 1))) < 5 * c.std() / np.sqrt(n)


def test_bounded_spacings_stay_within_their_bounds():
    N, q_max = 4, 0.6
    lam = (q_max - 1.0 / N) / (1.0 - 1.0 / N)
    fam = QFamily("bounded", N, lam=lam, sampler="spacings")
    u = philox_uniforms(fam.draws, 1 << 16)
    q = np.array(qn.fractions(fam, numpy_formulae(), np.float64, lambda d: u[d]))
    q = np.vstack([q, 1.0 - q.sum(axis=0)])
    floor = (1.0 - lam) / N
    # λ·s + (1-λ)/N with s in [0, 1]: one rounding each side (and the remainder's)
    assert q.min() >= floor - 4e-16 and q.max() <= q_max + 4e-16


@pytest.mark.parametrize("lattice,N", [("square", 4), ("triangular", 3)])
def test_spacings_conserve_the_weight(lattice, N):
    H = 24
    s = scene(width=6, height=H, lattice=lattice, q=SPACINGS, realisations=64, depths=[H], corr=False,
              hist=False)
    res = make_kernel(s).run_batch(0, 64)
    tol = (N + 2) * np.finfo(np.float64).eps * H                  # test_conservation's bound
    for g in res.granules:
        np.testing.assert_allclose(g["profile"].mean, np.arange(1, H + 1) * 1.0, rtol=tol, atol=0.0)


@pytest.mark.parametrize("backend", ["warp", "taichi"])
def test_backends_reproduce_the_reference_bit_for_bit(backend):
    pytest.importorskip(backend)
    sc = scene(width=8, height=7, lattice="square", q=SPACINGS, realisations=70, batch=32, corr=False)
    ref = grainstress.run(sc).dataset
    out = grainstress.run(sc.replace(**{"run.backend": backend, "run.device": device_of(backend)})).dataset
    assert out.attrs["backend"] == backend
    check(ref, out, 8, 1e-12)                                        # response samples: the same bits
    default = grainstress.run(scene(width=8, height=7, lattice="square", realisations=70, batch=32,
                                    corr=False)).dataset
    assert not np.array_equal(default.hist_counts.values, ref.hist_counts.values)   # another stream


@pytest.mark.parametrize("backend", ["warp", "taichi"])
def test_the_2d_q_model_with_three_legs_reproduces_the_reference(backend):
    """The 2D kernels share the family code: N = 3 on a 2D row with the bounded family (the 2+1-D case above
    takes uniform), float64: the same histogram counts, and statistics to rtol 1e-12 (the order of their float64
    sums, as tests/models/q's equivalence suites)."""
    pytest.importorskip(backend)
    from grainstress.testing.equivalence import assert_equivalent

    d = {"silo": {"width": 32, "height": 16}, "ensemble": {"realisations": 96, "seed": 5, "batch": 64},
         "model": {"kind": "q", "legs": 3, "q": {"family": "bounded", "q_max": 0.6, "sampler": "spacings"}},
         "observe": {"depths": [4, 16], "histogram": {"bins": 16, "u_max": 4.0}, "profile": True}}
    ref = grainstress.run(grainstress.Scene.from_dict(d)).dataset
    run = {"backend": backend, "device": device_of(backend)}
    out = grainstress.run(grainstress.Scene.from_dict({**d, "run": run})).dataset
    assert out.attrs["backend"] == backend
    np.testing.assert_array_equal(ref.hist_counts.values, out.hist_counts.values)
    assert_equivalent(ref, out, rtol=1e-12, atol=0.0)


def test_two_legs_draw_the_same_under_either_sampler():
    d = {"silo": {"width": 16, "height": 12}, "ensemble": {"realisations": 64, "seed": 3},
         "observe": {"depths": [12], "histogram": {"bins": 16, "u_max": 4.0}}}
    a = grainstress.run(grainstress.Scene.from_dict({**d, "model": {"kind": "q"}})).dataset
    b = grainstress.run(grainstress.Scene.from_dict({**d, "model": {"kind": "q", "q": SPACINGS}})).dataset
    np.testing.assert_array_equal(a.hist_counts.values, b.hist_counts.values)


def test_a_bad_sampler_is_refused_with_its_key():
    with pytest.raises(grainstress.SceneError) as err:
        grainstress.Scene.from_dict({"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 4},
                                     "model": {"kind": "q3d", "q": {"family": "uniform", "sampler": "sorted"}}})
    assert any(p.startswith("model.q.sampler:") and "spacings" in p for p in err.value.problems), err.value.problems

