"""The runner under hostile sizes and settings: batch ranges made lazily (2^32 realisations), a Dask
cluster without a dashboard or HTTP routes unless asked, quiet under -q, the guard naming the granule
that went non-finite, and the representable load range at both ends."""
from __future__ import annotations

import itertools
import tracemalloc
import urllib.error
import urllib.request

import numpy as np
import pytest

from grainstress.observables.moments import Moments
from grainstress.runners.ensemble import batch_ranges
from grainstress.runners.guard import NumericalError, check_batch
from grainstress.scene.limits import load_range
from tests.hostile.helpers import TINY, cli_subprocess


def test_batch_ranges_of_2_to_the_32_realisations_are_made_lazily():
    # the list the runner used to build held 2^27 tuples (~15 GB); the generator holds one at a time
    tracemalloc.start()
    ranges = batch_ranges(0, 1 << 32, 32)
    head = list(itertools.islice(ranges, 3))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert head == [(0, 32), (32, 64), (64, 96)]
    assert peak < 1 << 20, peak                       # bytes: far below one range per batch
    assert list(batch_ranges(64, 100, 32)) == [(64, 96), (96, 100)]


def test_a_cluster_made_here_serves_no_dashboard_and_consumes_ranges_lazily():
    from grainstress.runners.distributed import DASHBOARD, make_client, ordered_batches

    client = make_client(workers=1)
    try:
        port = client.scheduler_info()["services"]["dashboard"]
        assert port != int(DASHBOARD.rsplit(":", 1)[1])                 # not on 8787
        for route in ("/", "/status", "/info/main/workers.html", "/health"):   # and no routes at all
            with pytest.raises(urllib.error.HTTPError) as info:
                urllib.request.urlopen(f"http://127.0.0.1:{port}{route}", timeout=10)
            assert info.value.code == 404, route
        pulled = []

        def ranges():
            for r in [(0, 32), (32, 64), (64, 96), (96, 128)]:
                pulled.append(r)
                yield r

        from grainstress.scene import Scene
        toml = Scene.from_toml_text(TINY).replace(**{"ensemble.realisations": 128}).to_toml()
        batches = ordered_batches(client, toml, ranges(), in_flight=2)
        first = next(batches)
        assert first.r0 == 0 and len(pulled) <= 3     # at most in_flight + 1 ranges taken for the first result
        assert [b.r0 for b in batches] == [32, 64, 96]
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()


def test_quiet_run_with_workers_prints_nothing(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY)
    r = cli_subprocess("run", tmp_path / "tiny.toml", "-o", tmp_path / "r.h5", "-q", "--workers", "1",
                       cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout == "" and r.stderr == "", (r.stdout[-1000:], r.stderr[-1000:])
    assert {p.name for p in tmp_path.iterdir()} == {"tiny.toml", "r.h5", "r.png"}


class _Plan:
    precision = "float64"
    height = 4
    nominal_means = (1.0, 2.0, 3.0, 4.0)
    hist_depths = ()

    @staticmethod
    def instability_hint():
        return "lower the disorder"


def _granule(bad_at=None):
    mean = np.arange(1.0, 5.0)
    if bad_at is not None:
        mean[bad_at] = np.nan
    return {"profile": Moments(np.full(4, 32, np.int64), mean, np.ones(4))}


def test_the_guard_names_the_granule_and_the_index_that_went_non_finite():
    # a batch of realisations 64..127 given as one dict per granule: the second granule, depth index 2
    with pytest.raises(NumericalError) as info:
        check_batch(_Plan, [_granule(), _granule(bad_at=2)], 64, 128)
    msg = str(info.value)
    assert "realisations 96..127 (granule 3 at depth 3 of profile)" in msg, msg
    assert "lower the disorder" in msg


def test_the_guard_reads_the_granule_axis_of_stacked_summaries():
    stacked = {"profile": Moments(np.full((2, 4), 32, np.int64), np.ones((2, 4)), np.ones((2, 4)))}
    stacked["profile"].m2[1, 3] = np.inf
    with pytest.raises(NumericalError, match=r"realisations 32\.\.63 \(granule 1 at depth 4 of profile\)"):
        check_batch(_Plan, stacked, 0, 64)


@pytest.mark.parametrize("precision, low", [("float64", 1.0e-146), ("float32", 9.86e-32)])
def test_load_range_from_below_is_the_precisions_normal_range(precision, low):
    # max(tiny/eps of the precision, sqrt(tiny/eps) of float64): 1e-292 and 1e-146 in float64;
    # 1.18e-38/1.19e-7 = 9.86e-32 in float32 (3 significant digits, the rounding of the stated value)
    got, _ = load_range(precision, 16, 8, 96)
    assert got == pytest.approx(low, rel=1e-3)


def test_load_range_from_above_shrinks_with_the_silo():
    # the largest site weight W*H*|load| must stay below float32's max and its squares, summed over
    # W*R sites, below float64's: the first bounds float32 here, the second float64
    _, high32 = load_range("float32", 1 << 26, 1 << 24, 1 << 32)
    assert high32 == pytest.approx(float(np.finfo(np.float32).max) / 2.0 ** 50, rel=1e-12)
    _, high64 = load_range("float64", 1 << 26, 1 << 24, 1 << 32)
    assert high64 == pytest.approx(np.sqrt(float(np.finfo(np.float64).max) / 2.0 ** 58) / 2.0 ** 50, rel=1e-12)
    assert 1e12 < high32 < high64      # the schema's own cap (1e12) is inside both
