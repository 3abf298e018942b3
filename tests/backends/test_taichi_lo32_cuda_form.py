"""Taichi's Philox with the CUDA form of ``lo32`` (the low word multiplied again in 32 bits), run on the CPU.

On CUDA Taichi takes the low word of each Philox product from a second, 32-bit multiply
(:mod:`grainstress.backends.taichi.prims`, ``_lo32``): handed the truncated 64-bit product, LLVM widens the
round's xors to 64 bits (benchmarks/RESULTS.md §0).  The words are the same modulo 2^32 either way; the CUDA
suites check that on a GPU, and this test puts the arithmetic itself in CI: with ``_on_cuda`` forced true, the
CPU kernels compile the CUDA form and must reproduce the NumPy reference bit for bit (families whose
arithmetic is exact IEEE in the reference's order: the draws decide every value, so one wrong word would
move the state).
"""
import numpy as np
import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.backends.taichi import prims  # noqa: E402


def _scene(q, legs, width, backend):
    return grainstress.Scene.from_dict({
        "silo": {"width": width, "height": 11, "boundary": "open"},
        "model": {"legs": legs, "q": q},
        "ensemble": {"realisations": 40, "seed": 11, "batch": 32},
        "observe": {"depths": [3, 11], "histogram": {"bins": 10, "u_max": 4.0}, "fields": True},
        "run": {"backend": backend, "device": "cpu", "precision": "float32"}})


@pytest.mark.parametrize("q, legs, width", [({"family": "binary"}, 2, 44), ({"family": "uniform"}, 2, 46)])
def test_cuda_form_of_lo32_reproduces_numpy_bit_for_bit(monkeypatch, q, legs, width):
    calls = []
    monkeypatch.setattr(prims, "_on_cuda", lambda: calls.append(1) or True)
    ref = grainstress.run(_scene(q, legs, width, "numpy"))
    out = grainstress.run(_scene(q, legs, width, "taichi"))
    assert calls, "the Taichi kernels were not compiled here (a cached kernel of the CPU form ran)"
    assert sorted(out.fields) == sorted(ref.fields) == list(range(40))
    for r in ref.fields:                       # every grain of every stored realisation, exactly
        np.testing.assert_array_equal(out.fields[r], ref.fields[r], err_msg=f"realisation {r}")
    # integer counts: exact in any order (the float64 moments are summed in another order than NumPy's)
    np.testing.assert_array_equal(ref.dataset["hist_counts"].values, out.dataset["hist_counts"].values)
