"""The JAX ``lax.scan`` peer of the 2+1-D tensorial benchmark (``benchmarks/peers.py: jax_scan_tensorial3d``)
runs the scheme of the NumPy reference kernel.

The peer draws p with ``jax.random`` (not grainstress's Philox), so it is checked in two parts:

* p fixed (``p_fixed``: no draws): from the same top row, the bottom (F_t, F_x, F_y) of the peer equal
  the NumPy kernel's (:class:`grainstress.models.tensorial3d.numpy.T3Kernel`, its ``top`` with a random
  overload and its ``emit`` row by row), and the weightless response channel (a unit force at one grain)
  equals the kernel's unaveraged response samples from ``run_batch``.  The two run the same operations,
  but XLA may contract or reorder them, so they agree to rounding only (2 ulp of max |F| seen on this
  machine): the tolerance is 2·(n + 3)·eps·(1 + 2r)·M per row, summed over the H - 1 rows (each grain's
  n + 1 legs and its child's n + 2 terms are one rounding each, in each implementation; M = max |F| over
  the rows, (1 + 2r)·M bounds the legs' terms; the stable scheme adds the rows' errors without amplifying
  them at these depths), eps of the state precision.
* p uniform on [0, p_max]: the layer mean of σzz at row t (0-based) is exactly (t + 1)·w_g on a periodic
  layer (each parent emits what it holds), to the rounding of the row sums, (n + 3)·eps·A_s per row s
  (A_s the layer mean of |F_t| + |F_x| + |F_y|; as ``test_force_conservation.py``), accumulated over
  the rows above, plus the mean's own sum, (W² - 1)·eps·A_t; and the layers are disordered.
"""
import numpy as np
import pytest

pytest.importorskip("jax")

import grainstress  # noqa: E402
from benchmarks import peers  # noqa: E402
from grainstress.models.registry import make_kernel, plan_from_scene  # noqa: E402
from grainstress.models.tensorial3d.numpy import T3Kernel  # noqa: E402

N_LEGS = 4   # the square star


def scene(W, H, B, precision, tan_psi, p, **extra):
    d = {"name": "jax-peer", "silo": {"width": W, "height": H},
         "model": {"kind": "three_leg_3d", "lattice": "square", "tan_psi": tan_psi, "p": p},
         "ensemble": {"realisations": B, "seed": 1, "batch": B},
         "run": {"backend": "numpy", "device": "cpu", "precision": precision}}
    for key, value in extra.items():
        d[key] = value
    return grainstress.Scene.from_dict(d)


def rounding_tol(precision, tan_psi, rows, M):
    return 2 * (N_LEGS + 3) * np.finfo(precision).eps * (1 + 2 / tan_psi) * M * (rows - 1)


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("tan_psi, p", [(1.0, 0.3), (1.3, 0.0)])
def test_fixed_p_rows_equal_the_numpy_kernel(precision, tan_psi, p):
    W, H, B = 8, 16, 3
    s = scene(W, H, B, precision, tan_psi, p, load={"grain_weight": 1.0, "overload": {"kind": "random", "A0": 2.0}},
              observe={"profile": False})
    k = T3Kernel(plan_from_scene(s))
    rs = np.arange(B)
    f, _ = k.top(rs)
    top, M = f[0].copy(), 0.0
    for t in range(H - 1):
        f = k.emit(f, k.coefficients(rs, t), k.plan.grain_weight)
        M = max(M, *(float(np.abs(c).max()) for c in f))
    got, _ = peers.jax_tensorial3d_layers(B, W, H, precision, tan_psi=tan_psi, p_fixed=p, top=top)
    tol = rounding_tol(precision, tan_psi, H, M)
    assert np.abs(f[1]).max() > 0.1                      # the shear components are exercised
    for comp, (ref, out) in enumerate(zip(f, got)):
        assert out.dtype == ref.dtype
        err = np.abs(out.astype(np.float64) - ref).max()
        assert err <= tol, (comp, err, tol)


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_fixed_p_response_equals_the_numpy_samples(precision):
    W, H, src = 9, 14, (3, 5)
    s = scene(W, H, 2, precision, 1.0, 0.2,
              observe={"depths": [H], "profile": False,
                       "response": {"depths": [H], "source": src[0], "source_y": src[1], "samples": 2}})
    res = make_kernel(s).run_batch(0, 2)
    top = np.zeros((1, W, W))
    top[0, src[1], src[0]] = 1.0
    (gt, _, _), means = peers.jax_tensorial3d_layers(1, W, H, precision, p_fixed=0.2, body=0.0, top=top)
    tol = rounding_tol(precision, 1.0, H, 1.0)           # |g| <= 1 on every row here
    for r in (0, 1):
        assert np.abs(res.samples[r][0] - gt[0]).max() <= tol
    assert np.abs(gt).max() > 1e-2                       # a spread response, not a vanishing one
    assert np.allclose(means[:, 0, 0], 1.0 / (W * W), rtol=0, atol=H * np.finfo(precision).eps)


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_random_p_conserves_the_mean_sigma_zz_at_every_depth(precision):
    W, H, B = 16, 40, 4
    (ft, _, _), m = peers.jax_tensorial3d_layers(B, W, H, precision, p_max=0.5)
    eps = np.finfo(precision).eps
    mean, A = m[..., 0].astype(np.float64), m[..., 1].astype(np.float64)       # (H, B)
    depth = np.arange(1, H + 1)[:, None]
    tol = eps * ((N_LEGS + 3) * (np.cumsum(A, axis=0) - A) + (W * W - 1) * A)
    assert np.all(np.abs(mean - depth) <= tol), np.abs(mean - depth).max()
    # disordered: σzz spreads about its mean, and the realisations differ
    assert np.all(ft.std(axis=(1, 2)) > 0.05 * H)
    assert not np.allclose(ft[0], ft[1])


def test_tensorial3d_rows_carry_the_jax_peer(monkeypatch):
    from benchmarks import tensorial3d
    from benchmarks.kernels import _fmt, _row

    monkeypatch.setattr(tensorial3d, "LAYER_SHAPES", {"tiny": {"tiny": (2, 8, 6)}})
    rows = tensorial3d.tensorial3d_rows("tiny", ["peers"], 1, 1e6, lambda b: ["cpu"], _row, _fmt, on_gpu=True)
    assert [(r["backend"], r["precision"], r["model"], r["columns"]) for r in rows] == \
        [("jax-scan", "float32", "tensorial3d", "8x8"), ("jax-scan", "float64", "tensorial3d", "8x8")]
    assert all(r["error"] is None and r["seconds"] > 0 for r in rows)
    assert tensorial3d.tensorial3d_rows("tiny", ["peers"], 1, 1e6, lambda b: ["cpu"], _row, _fmt, on_gpu=False) == []
