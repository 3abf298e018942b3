"""The Warp binding of Philox4x32-10 reproduces Random123's known-answer vectors (kat_vectors),
and its word -> float maps are the NumPy reference's, bit for bit."""
import numpy as np
import pytest

wp = pytest.importorskip("warp")

from grainstress.backends.numpy.prims import u01_f32, u01_f64  # noqa: E402
from grainstress.backends.warp.prims import F  # noqa: E402
from grainstress.testing.kat import PHILOX4X32_7_KAT, PHILOX4X32_10_KAT  # noqa: E402

KAT = PHILOX4X32_10_KAT  # Random123's kat_vectors (grainstress.testing.kat)

philox = F["float64"].philox4x32_10
f32 = F["float32"].u01_f32
f64 = F["float64"].u01_f64


@wp.func
def _store_words(out: wp.array2d(dtype=wp.uint32), i: int, w0: wp.uint32, w1: wp.uint32, w2: wp.uint32,
                 w3: wp.uint32):
    """Row i of ``out`` = the four output words of one Philox evaluation."""
    out[i, 0] = w0
    out[i, 1] = w1
    out[i, 2] = w2
    out[i, 3] = w3


@wp.kernel(enable_backward=False, module="unique")
def _philox_kernel(args: wp.array2d(dtype=wp.uint32), out: wp.array2d(dtype=wp.uint32),
                   u32: wp.array2d(dtype=wp.float32), u64: wp.array2d(dtype=wp.float64)):
    i = wp.tid()
    w0, w1, w2, w3 = philox(args[i, 0], args[i, 1], args[i, 2], args[i, 3], args[i, 4], args[i, 5])
    _store_words(out, i, w0, w1, w2, w3)
    u32[i, 0] = f32(w0)
    u32[i, 1] = f32(w1)
    u32[i, 2] = f32(w2)
    u32[i, 3] = f32(w3)
    u64[i, 0] = f64(w0, w1)
    u64[i, 1] = f64(w2, w3)


def test_warp_philox4x32_10_known_answer_vectors_and_uniforms():
    args = np.array([c + k for c, k, _ in KAT], dtype=np.uint32)
    out = wp.zeros((3, 4), dtype=wp.uint32, device="cpu")
    u32 = wp.zeros((3, 4), dtype=wp.float32, device="cpu")
    u64 = wp.zeros((3, 2), dtype=wp.float64, device="cpu")
    wp.launch(_philox_kernel, dim=3, inputs=[wp.array(args, dtype=wp.uint32, device="cpu"), out, u32, u64],
              device="cpu")
    words = out.numpy()
    assert [tuple(int(w) for w in row) for row in words] == [e for _, _, e in KAT]
    assert (u32.numpy() == u01_f32(words)).all()
    assert (u64.numpy() == u01_f64(words[:, 0::2], words[:, 1::2])).all()


philox7 = F["float64"].philox4x32_7


@wp.kernel(enable_backward=False, module="unique")
def _philox7_kernel(args: wp.array2d(dtype=wp.uint32), out: wp.array2d(dtype=wp.uint32)):
    i = wp.tid()
    w0, w1, w2, w3 = philox7(args[i, 0], args[i, 1], args[i, 2], args[i, 3], args[i, 4], args[i, 5])
    _store_words(out, i, w0, w1, w2, w3)


def test_warp_philox4x32_7_known_answer_vectors():
    args = np.array([c + k for c, k, _ in PHILOX4X32_7_KAT], dtype=np.uint32)
    out = wp.zeros((3, 4), dtype=wp.uint32, device="cpu")
    wp.launch(_philox7_kernel, dim=3, inputs=[wp.array(args, dtype=wp.uint32, device="cpu"), out], device="cpu")
    assert [tuple(int(w) for w in row) for row in out.numpy()] == [e for _, _, e in PHILOX4X32_7_KAT]
