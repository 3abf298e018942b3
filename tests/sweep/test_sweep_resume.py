"""An interrupted sweep continues where it stopped and ends with the same bits as an uninterrupted one."""
import pytest

import grainstress
from grainstress.runners.ensemble import open_results
from grainstress.runners.sweep import SweepError, open_sweep

from tests.sweep._helpers import VARY, assert_bits_equal, scene

RESULT = ["profile_mean", "profile_m2", "hist_counts", "response_mean", "response_samples", "point_done", "scene_toml"]


def interrupt_after(batches: int):
    seen = {"n": 0}

    def on_batch(res):
        seen["n"] += 1
        if seen["n"] == batches:
            raise KeyboardInterrupt

    return on_batch


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    return grainstress.sweep(scene(64), VARY, tmp_path_factory.mktemp("whole") / "s.h5")


def test_resume_mid_point_gives_the_uninterrupted_bits(tmp_path, uninterrupted):
    out, sc = tmp_path / "s.h5", scene(64)
    parts = out.with_name(out.name + ".parts")
    # 2 batches per point: the 3rd batch is the first half of point 1 (grid order, last key fastest)
    with pytest.raises(KeyboardInterrupt):
        grainstress.sweep(sc, VARY, out, on_batch=interrupt_after(3))
    partial = open_sweep(out)
    assert partial.attrs["points_completed"] == 1
    assert partial.point_done.values.tolist() == [[True, False], [False, False]]
    assert open_results(parts / "point-0001.h5").completed == 32          # the batch in flight is lost, no more
    with pytest.raises(FileExistsError, match="--resume"):
        grainstress.sweep(sc, VARY, out)
    ran = []
    ds = grainstress.sweep(sc, VARY, out, resume=True, on_point=lambda i, n, where: ran.append(i),
                           on_batch=lambda res: ran.append(("batch", res.completed)))
    # point 0 is taken from its file, point 1 continues from realisation 32, points 2 and 3 run whole
    assert [r for r in ran if isinstance(r, tuple)] == [("batch", 64)] + [("batch", 32), ("batch", 64)] * 2
    assert not parts.exists()
    # every result variable; point_* provenance (wall time, git revision) may differ between the two
    results = [v for v in uninterrupted.variables if not v.startswith("point_")] + ["point_done"]
    assert_bits_equal(ds, uninterrupted, names=results)
    assert_bits_equal(open_sweep(out), uninterrupted, names=RESULT)


def test_resume_of_a_finished_sweep_runs_nothing(tmp_path):
    out, sc = tmp_path / "s.h5", scene()
    first = grainstress.sweep(sc, {"model.p.p_max": [0.5]}, out)
    ran = []
    again = grainstress.sweep(sc, {"model.p.p_max": [0.5]}, out, resume=True, on_point=lambda *a: ran.append(a))
    assert ran == []
    assert_bits_equal(again, first, names=RESULT)


def test_resume_refuses_another_sweep(tmp_path):
    out, sc = tmp_path / "s.h5", scene(64)
    with pytest.raises(KeyboardInterrupt):
        grainstress.sweep(sc, VARY, out, on_batch=interrupt_after(3))
    with pytest.raises(SweepError, match="other values"):
        grainstress.sweep(sc, {"model.p.p_max": [0.5, 0.9], "load.grain_weight": [1.0, 2.0]}, out, resume=True)
    with pytest.raises(SweepError, match="another scene"):
        grainstress.sweep(sc, VARY, out, resume=True, **{"ensemble.seed": 9})
    # --overwrite starts again from nothing
    ds = grainstress.sweep(sc, {"model.p.p_max": [0.5]}, out, overwrite=True)
    assert ds.attrs["points"] == 1 and not out.with_name(out.name + ".parts").exists()
