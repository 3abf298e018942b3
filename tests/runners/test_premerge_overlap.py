"""The runner with the device-side pre-merge and the batches computed one ahead (runners/overlap.py).

* batch-size and resume invariance with the pre-merge on: every numeric dataset of the file (the
  merge tree's nodes included) hashes the same as the per-granule path, for several batch sizes
  and for a run interrupted (Ctrl-C) and resumed;
* the pre-merge is what the runner used (the kernel returned nodes);
* the worker thread: results in order, the kernel's exception raised at its batch's place with the
  batches before it written, Ctrl-C (a KeyboardInterrupt from ``on_batch``) leaving the file with the
  batches completed and no thread behind, and :func:`prefetched` stopping its worker when closed.
"""
import os
import threading
import time

import pytest

pytest.importorskip("warp")

import grainstress  # noqa: E402
from grainstress.runners import ensemble  # noqa: E402
from grainstress.runners.overlap import prefetched  # noqa: E402
from tests.conftest import run_interrupted  # noqa: E402
from tests.golden.corpus import CASES, dataset_hashes  # noqa: E402

SCENES = ["q-uniform-warp-f32-sweep", "three-leg-random-warp-f64-sweep"]
DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")


def _scene(name, **over):
    return grainstress.Scene.from_dict(CASES[name]["scene"]).replace(**{"ensemble.realisations": 999, "run.device": DEVICE, **over})


def _hashes(path):
    return {k: v for k, v in dataset_hashes(path).items() if "wall" not in k}


@pytest.mark.parametrize("name", SCENES)
def test_premerged_runs_are_the_per_granule_bits_for_any_batch(name, tmp_path, monkeypatch):
    monkeypatch.setenv("GRAINSTRESS_PREMERGE", "0")
    grainstress.run(_scene(name, **{"ensemble.batch": 32}), tmp_path / "ref.h5", progress=False)
    ref = _hashes(tmp_path / "ref.h5")
    monkeypatch.setenv("GRAINSTRESS_PREMERGE", "1")
    # the batch computed ahead on a second thread too (the default on every device; on CUDA this is the check
    # of Warp's launches from that thread: GRAINSTRESS_WARP_TEST_DEVICE=cuda)
    monkeypatch.setenv("GRAINSTRESS_OVERLAP", "1")
    seen = []
    real = ensemble.check_premerged
    monkeypatch.setattr(ensemble, "check_premerged", lambda plan, nodes, *a: (seen.append(len(nodes)), real(plan, nodes, *a)))
    for batch in (999, 96, 160, 224):
        out = tmp_path / f"b{batch}.h5"
        grainstress.run(_scene(name, **{"ensemble.batch": batch}), out, progress=False)
        assert _hashes(out) == ref, batch
    assert seen and max(seen) > 1      # the batches came pre-merged, several blocks each
    out = tmp_path / "resumed.h5"
    run_interrupted(_scene(name, **{"ensemble.batch": 160}), out, batches=2)
    assert grainstress.open(out).completed == 320
    grainstress.run(_scene(name, **{"ensemble.batch": 160}), out, resume=True, progress=False)
    assert _hashes(out) == ref


def test_kernel_error_is_raised_at_its_batch_with_earlier_batches_written(tmp_path, monkeypatch):
    made = ensemble.make_kernel

    def failing(scene, plan):
        k = made(scene, plan)
        run = k.run_batch

        def run_batch(r0, r1):
            if r0 >= 320:
                raise RuntimeError("device fell over")
            return run(r0, r1)
        k.run_batch = run_batch
        return k

    monkeypatch.setattr(ensemble, "make_kernel", failing)
    out = tmp_path / "o.h5"
    before = threading.active_count()
    with pytest.raises(RuntimeError, match="device fell over"):
        grainstress.run(_scene(SCENES[0], **{"ensemble.batch": 160}), out, progress=False)
    assert grainstress.open(out).completed == 320
    assert threading.active_count() == before


def test_interrupt_leaves_completed_batches_and_no_thread(tmp_path):
    before = threading.active_count()
    out = tmp_path / "o.h5"
    run_interrupted(_scene(SCENES[1], **{"ensemble.batch": 96}), out, batches=3)
    assert grainstress.open(out).completed == 288
    assert threading.active_count() == before


def test_prefetched_order_errors_and_close():
    calls = []

    def make(r0, r1):
        calls.append(r0)
        if r0 == 3:
            raise ValueError("at 3")
        return r0

    got = []
    with pytest.raises(ValueError, match="at 3"):
        for x in prefetched(make, [(i, i + 1) for i in range(6)]):
            got.append(x)
    assert got == [0, 1, 2] and 4 not in calls

    def slow(r0, r1):
        time.sleep(0.01)
        return r0

    gen = prefetched(slow, [(i, i + 1) for i in range(10 ** 6)])
    assert [next(gen) for _ in range(3)] == [0, 1, 2]
    before = threading.active_count()
    gen.close()
    assert threading.active_count() == before - 1


def test_guard_on_premerged_nodes_fails_exactly_when_a_granule_would():
    import numpy as np

    from grainstress.models.registry import plan_from_scene
    from grainstress.observables.moments import Moments, premerge
    from grainstress.runners.guard import NumericalError, check_batch, check_premerged

    plan = plan_from_scene(_scene("q-uniform-warp-f64-reg"))
    G, H, n = 7, plan.height, 32 * plan.width
    nominal = np.asarray(plan.nominal_means, np.float64)

    def batch(bad=None, nan=False):
        m2 = np.full((G, H), float(n))
        if bad is not None:
            m2[bad, 4] = n * (1e9 * nominal[4]) ** 2
        mean = np.broadcast_to(nominal, (G, H)).copy()
        if nan:
            mean[5, 2] = np.nan
        return {"profile": Moments(np.full((G, H), n, np.int64), mean, m2)}

    def std_max(st):
        m = st["profile"]
        return {"profile": np.sqrt(np.maximum(m.m2, 0.0) / m.n).max(axis=0)}

    for kwargs, what in (({}, None), ({"bad": 3}, "fluctuates"), ({"nan": True}, "non-finite")):
        st = batch(**kwargs)
        nodes = premerge(st, 3)
        if what is None:
            check_batch(plan, st, 96, 96 + 32 * G)
            check_premerged(plan, nodes, std_max(st), 96, 96 + 32 * G)
            continue
        for check in (lambda: check_batch(plan, st, 96, 96 + 32 * G),
                      lambda: check_premerged(plan, nodes, std_max(st), 96, 96 + 32 * G)):
            with pytest.raises(NumericalError, match=what) as info:
                check()
            assert "depth 5" in str(info.value) or what == "non-finite"
