"""A sweep on a Dask cluster (one client for every point) gives the same bits as the serial sweep."""
import pytest

import grainstress

from tests.sweep._helpers import assert_bits_equal, scene

pytest.importorskip("distributed")


def test_sweep_with_two_workers_equals_the_serial_sweep():
    sc = scene(64)          # two batches per point: both workers get one
    vary = {"model.p.p_max": [0.5, 1.0]}
    serial = grainstress.sweep(sc, vary)
    on_cluster = grainstress.sweep(sc, vary, workers=2)
    assert on_cluster.attrs["workers"] == 2          # both points ran on the one 2-worker cluster
    assert_bits_equal(on_cluster, serial, names=[v for v in serial.variables if not v.startswith("point_")])
