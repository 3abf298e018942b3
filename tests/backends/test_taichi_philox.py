"""The Taichi binding of Philox4x32-10 reproduces Random123's known-answer vectors (kat_vectors),
and a block of K columns drawn in a kernel is the NumPy reference's row of uniforms, bit for bit
(K = 4 columns per call in float32, 2 in float64; see grainstress.formulae.uniform)."""
import numpy as np
import pytest

ti = pytest.importorskip("taichi")

from grainstress.backends.numpy.rng import row_uniforms  # noqa: E402
from grainstress.backends.taichi import runtime  # noqa: E402
from grainstress.backends.taichi.draws import make_draws  # noqa: E402
from grainstress.backends.taichi.prims import physics  # noqa: E402
from grainstress.testing.kat import PHILOX4X32_7_KAT, PHILOX4X32_10_KAT  # noqa: E402

KAT = PHILOX4X32_10_KAT  # Random123's kat_vectors (grainstress.testing.kat)


@pytest.mark.parametrize("name,KAT", [("philox4x32_10", KAT), ("philox4x32_7", PHILOX4X32_7_KAT)])
def test_taichi_philox4x32_known_answer_vectors(name, KAT):
    runtime.ensure("cpu")
    philox = getattr(physics("float64"), name)

    @ti.kernel
    def kat(args: ti.types.ndarray(dtype=ti.u32, ndim=2), out: ti.types.ndarray(dtype=ti.u32, ndim=2)):
        for i in range(args.shape[0]):
            w0, w1, w2, w3 = philox(args[i, 0], args[i, 1], args[i, 2], args[i, 3], args[i, 4], args[i, 5])
            out[i, 0] = w0
            out[i, 1] = w1
            out[i, 2] = w2
            out[i, 3] = w3

    args = np.array([c + k for c, k, _ in KAT], dtype=np.uint32)
    out = np.zeros((len(KAT), 4), dtype=np.uint32)
    kat(args, out)
    assert [tuple(int(w) for w in row) for row in out] == [e for _, _, e in KAT]


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_taichi_block_draws_are_the_reference_row_uniforms(precision):
    runtime.ensure("cpu")
    seed, rs, row, width, n_draws, stream = 0xDEADBEEF, np.array([0, 5, 2**32 - 1]), 3, 10, 2, 1
    K = 4 if precision == "float32" else 2
    draws = make_draws(precision, n_draws, stream)
    real = ti.f32 if precision == "float32" else ti.f64
    nblk = -(-width // K)

    @ti.kernel
    def fill(r: ti.types.ndarray(dtype=ti.i64, ndim=1), out: ti.types.ndarray(dtype=real, ndim=3),
             seed: ti.u32, t: ti.i32):
        for b, blk in ti.ndrange(r.shape[0], nblk):
            u = draws(seed, r[b], t, blk)
            for lane in ti.static(range(K)):
                for d in ti.static(range(n_draws)):
                    out[b, d, blk * K + lane] = u[lane, d]

    out = np.zeros((len(rs), n_draws, nblk * K), dtype=precision)
    fill(rs.astype(np.int64), out, seed, row)
    for d in range(n_draws):
        ref = row_uniforms(seed, rs, row, width, d, stream, precision)
        np.testing.assert_array_equal(out[:, d, :width], ref)
