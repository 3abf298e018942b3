"""The device-side pre-merge of the Warp kernels gives the merge tree's own bits (backends/warp/premerge.py).

For every q-model and tensorial Warp scene of the golden corpus (every scheme, effect and precision
there), batches that start on unaligned granules and end on a short granule are run twice on one
kernel: once returning per-granule summaries, merged on the host by ``observables.moments.premerge``
(the MergeTree's own merges, with ``hist_frac`` added as the runner adds it), once pre-merged on the
device (``kernel.premerge``).  Every node must be the same bits (NaN payloads included: compared as
bytes), the same shapes and dtypes, and the guard's per-granule maxima the host's.  Also: the block
decomposition, and ``MergeTree.extend`` against ``MergeTree.push``.
"""
import os

import numpy as np
import pytest

wp = pytest.importorskip("warp")

from grainstress.backends.contract import Premerge  # noqa: E402
from grainstress.models.registry import make_kernel, plan_from_scene  # noqa: E402
from grainstress.observables.histogram import add_granule_fractions  # noqa: E402
from grainstress.observables.moments import MergeTree, Moments, blocks, premerge, stack  # noqa: E402
from grainstress.scene import Scene  # noqa: E402
from tests.golden.corpus import CASES, _environ  # noqa: E402

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")
# the 2D q-model and tensorial kernels pre-merge; the 2+1-D kernels (whose batches are a few realisations of
# W² grains) return their granules, which the runner merges on the host
WARP_CASES = [n for n in CASES if "warp" in n and "characteristics" not in n
              and not CASES[n]["scene"]["model"]["kind"].endswith(("3d", "_3d"))]
# (r0, r1): aligned from 0 with a level-3 block; unaligned start and a short last granule; odd offsets
RANGES = [(0, 320), (96, 600), (160, 391)]


def assert_same_nodes(host, device):
    assert [L for L, _ in host] == [L for L, _ in device]
    for (_, x), (_, y) in zip(host, device):
        assert list(x) == list(y)
        for k in x:
            if isinstance(x[k], Moments):
                for f in ("n", "mean", "m2"):
                    a, b = np.asarray(getattr(x[k], f)), np.asarray(getattr(y[k], f))
                    assert (a.shape, a.dtype) == (b.shape, b.dtype), f"{k}.{f}"
                    assert a.tobytes() == b.tobytes(), f"{k}.{f}"
            else:
                assert x[k].dtype == y[k].dtype and np.array_equal(x[k], y[k]), k


@pytest.mark.parametrize("name", WARP_CASES)
def test_device_nodes_are_the_host_merge_trees_bits(name):
    case = CASES[name]
    with _environ(case["env"]):
        scene = Scene.from_dict(case["scene"]).replace(**{"ensemble.realisations": 600, "run.device": DEVICE})
        kernel = make_kernel(scene, plan_from_scene(scene))
        for r0, r1 in RANGES:
            kernel.premerge = None
            ref = kernel.run_batch(r0, r1)
            stacked = add_granule_fractions(stack(ref.granules))
            kernel.premerge = Premerge()
            got = kernel.run_batch(r0, r1)
            assert got.granules is None
            assert_same_nodes(premerge(stacked, r0 // 32), got.nodes)
            for key, v in got.std_max.items():
                m = stacked[key]
                n = np.maximum(np.broadcast_to(m.n, m.mean.shape).astype(np.float64), 1.0)
                np.testing.assert_array_equal(np.sqrt(np.maximum(m.m2, 0.0) / n).max(axis=0), v, err_msg=key)
            assert set(got.std_max) == {"profile", "hist_u"} & set(stacked)
            assert got.samples.keys() == ref.samples.keys()
            for r in ref.samples:
                np.testing.assert_array_equal(ref.samples[r], got.samples[r])


def test_without_hist_frac_when_not_asked():
    case = CASES["q-uniform-warp-f64-reg"]
    scene = Scene.from_dict(case["scene"]).replace(**{"run.device": DEVICE})
    kernel = make_kernel(scene, plan_from_scene(scene))
    kernel.premerge = Premerge(hist_frac=False, std_max=())
    got = kernel.run_batch(0, 64)
    assert [L for L, _ in got.nodes] == [1] and "hist_frac" not in got.nodes[0][1] and not got.std_max


def test_blocks_tile_the_batch_aligned_and_largest_first():
    assert blocks(0, 8) == [(0, 3)]
    assert blocks(5, 8) == [(0, 0), (1, 1), (3, 2), (7, 0)]
    for g0 in range(0, 40):
        for m in range(1, 40):
            b = blocks(g0, m)
            assert sum(1 << L for _, L in b) == m
            i = 0
            for j, L in b:
                assert j == i and (g0 + j) % (1 << L) == 0
                i += 1 << L


def test_extend_with_premerged_nodes_is_push():
    rng = np.random.default_rng(3)
    def granules(n):
        return {"x": Moments(np.full((n, 4), 32, np.int64), rng.normal(size=(n, 4)), rng.random((n, 4))),
                "c": rng.integers(0, 9, (n, 3))}
    a, b = MergeTree(), MergeTree()
    for n in (3, 5, 1, 8, 7):
        g = granules(n)
        a.push(g, n)
        b.extend(premerge(g, b.count), n)
    assert a.count == b.count and [L for L, _ in a.nodes] == [L for L, _ in b.nodes]
    ra, rb = a.result(), b.result()
    assert ra["x"].mean.tobytes() == rb["x"].mean.tobytes() and ra["x"].m2.tobytes() == rb["x"].m2.tobytes()
    assert np.array_equal(ra["c"], rb["c"])
    with pytest.raises(ValueError, match="do not tile"):
        b.extend(premerge(granules(2), b.count + 1), 2)
