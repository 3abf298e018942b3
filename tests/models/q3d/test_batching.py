"""Batch sizes of the 2+1-D q-model come from memory, and a 1024 x 1024 x 1024 silo with 64 realisations fits
one 80 GB GPU.

The runner sizes batches as in 2D (:func:`grainstress.runners.batching.auto_batch`): per realisation
the NumPy reference's working set, now per W² grains of a row — channels × itemsize × (N + 6) layers
of state and leg amounts, 8 bytes per grain for the float64 observer copy (16 with a correlation),
8 per grain and response depth for the response rows — against the kernel's budget, in whole
granules of 32 (at least one).  The Warp kernel itself holds much less (:func:`device_bytes`: two
layers per channel, the response rows and a few sums per thread and row), so a batch the runner
sizes for the reference always fits the card it runs on.  The arithmetic is exact integers, so the
tests are exact.
"""
import numpy as np
import pytest

import grainstress
from grainstress.models.registry import plan_from_scene
from grainstress.runners.batching import auto_batch

pytest.importorskip("warp")
from grainstress.models.q3d.warp.kernel import Q3Kernel, device_bytes  # noqa: E402

CARD = 80 * 10 ** 9                                  # bytes of one 80 GB GPU
CUDA_BUDGET = int(min(4 << 30, 0.4 * CARD))          # WarpHost._budget on CUDA (0.4 of the free memory, <= 4 GiB)


class Budget:
    def __init__(self, b):
        self.batch_budget_bytes = b


def big_scene(precision):
    return grainstress.Scene.from_dict({
        "silo": {"width": 1024, "height": 1024}, "model": {"kind": "q3d", "lattice": "square"},
        "ensemble": {"realisations": 64, "seed": 1},
        "observe": {"depths": [256, 512, 1024], "histogram": {"bins": 64, "u_max": 8.0}, "profile": True,
                    "response": {"depths": [256, 512, 1024], "samples": 1}, "correlation": {"max_lag": 8}},
        "run": {"backend": "warp", "device": "cpu", "precision": precision}})


@pytest.mark.parametrize("precision,itemsize", [("float32", 4), ("float64", 8)])
def test_a_1024_cubed_silo_fits_one_80GB_card(precision, itemsize):
    plan = plan_from_scene(big_scene(precision))
    W2 = 1024 * 1024
    per_real = W2 * (itemsize * 2 * (4 + 6) + 8 * 2 + 8 * 3)
    expect = max(32, (min(CUDA_BUDGET // per_real, 64) // 32) * 32)
    B = auto_batch(plan, Budget(CUDA_BUDGET), 64)
    assert B == expect == 32                         # two batches of one granule for 64 realisations
    k = Q3Kernel(plan, device="cpu")                 # nothing compiles until a launch
    rc = k._rows_per_chunk(B)
    total = device_bytes(plan, k.spec, B, rc)
    state = 2 * 2 * B * W2 * itemsize                # two layers per realisation and channel (w, g)
    assert state < total < 3 * (1 << 30) < CARD     # f64: 1 GiB of state, 2.0 GiB in all
    # every device buffer indexes with int32: the largest, the response rows, has < 2^31 elements
    assert 3 * W2 * B < 2 ** 31 and B * W2 < 2 ** 31
    # and the thread geometry of the row launches: strips x segments per realisation, B of them
    assert (k.spec.strip, k.spec.segment) == ((8, 16) if precision == "float32" else (2, 16))
    assert B * k.spec.threads == 32 * (1024 // k.spec.strip) * 64


def test_small_layers_batch_from_the_budget():
    s = grainstress.Scene.from_dict({"silo": {"width": 64, "height": 8}, "model": {"kind": "q3d"},
                                     "ensemble": {"realisations": 10000},
                                     "observe": {"depths": [8], "histogram": {"bins": 8, "u_max": 4.0}}})
    plan = plan_from_scene(s)
    per_real = 64 * 64 * (8 * 1 * (4 + 6) + 8)      # float64, no response, no correlation
    for budget in (128 << 20, 96 << 20, 1 << 20):
        assert auto_batch(plan, Budget(budget), 10000) == max(32, (budget // per_real) // 32 * 32)
    assert auto_batch(plan, Budget(1 << 40), 100) == 128   # never more than the ensemble, in whole granules
