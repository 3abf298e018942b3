"""Progress moves: with ``ensemble.batch = "auto"`` a run on one process is split into batches of about
2 s each (grainstress/runners/pacing.py) instead of one lone batch, never above the memory bound, in
whole granules, and with the same bits as one batch.  Exact: batch sizes are integers and the merge
is in realisation order."""
from __future__ import annotations

import itertools

import numpy as np

import grainstress
from grainstress.observables.moments import GRANULE
from grainstress.runners.pacing import TARGET_S, paced_ranges


def _clock(seconds_per_call):
    return itertools.count(0.0, seconds_per_call).__next__


def test_paced_ranges_tile_the_run_in_whole_granules_below_the_cap():
    for per_call, cap in ((0.01, 2048), (0.5, 4096), (3.0, 640)):
        ranges = list(paced_ranges(96, 5000, cap, clock=_clock(per_call)))
        assert ranges[0][0] == 96 and ranges[-1][1] == 5000
        assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))           # contiguous
        sizes = [r1 - r0 for r0, r1 in ranges]
        assert all(s % GRANULE == 0 and 0 < s <= cap for s in sizes[:-1])        # whole granules, bounded


def test_paced_batch_sizes_follow_the_measured_rate():
    # every batch takes 1 s: the next one holds TARGET_S seconds worth at that rate
    sizes = [r1 - r0 for r0, r1 in paced_ranges(0, 1 << 16, 1 << 20, clock=_clock(1.0))]
    assert sizes[0] == (1 << 16) // 16
    assert sizes[1] == sizes[0] * TARGET_S / 1.0


def test_auto_batch_splits_a_lone_batch_and_keeps_the_bits():
    base = {"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 1024, "seed": 9},
            "observe": {"depths": [8], "histogram": {"bins": 8, "u_max": 4.0}, "profile": True},
            "run": {"backend": "numpy"}}
    batches = []
    auto = grainstress.run(grainstress.Scene.from_dict(base), on_batch=lambda r: batches.append(r.completed))
    assert len(batches) >= 2 and batches[0] == 1024 // 16        # was one batch of 1024 (the memory bound)
    one = grainstress.run(grainstress.Scene.from_dict({**base, "ensemble": {**base["ensemble"], "batch": 1024}}))
    for v in ("profile_mean", "profile_m2", "hist_counts"):
        np.testing.assert_array_equal(auto.dataset[v].values, one.dataset[v].values)
