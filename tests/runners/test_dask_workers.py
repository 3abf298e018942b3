"""Dask: results are bit-identical for 1, 2 and 4 workers, and a worker killed
mid-run loses nothing and counts nothing twice (its batch is rescheduled)."""
import os

import numpy as np
import pytest

import grainstress

distributed = pytest.importorskip("distributed")

SCENE = dict(silo={"width": 64, "height": 48}, ensemble={"realisations": 320, "seed": 4, "batch": 32},
             observe={"depths": [16, 48], "histogram": {"bins": 16, "u_max": 5.0},
                      "response": {"depths": [48], "samples": 2}, "correlation": {"max_lag": 4}})


def assert_same(a, b):
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.fixture(scope="module")
def reference():
    from tests.conftest import make_scene
    s = make_scene(**SCENE)
    return s, grainstress.run(s).dataset


def test_results_identical_for_1_2_and_4_workers(reference):
    scene, ref = reference
    for n in (1, 2, 4):
        ds = grainstress.run(scene, workers=n).dataset
        assert ds.attrs["workers"] == n
        assert_same(ref, ds)


def test_local_cluster_listens_on_loopback_only():
    from grainstress.runners.distributed import make_client
    client = make_client(workers=1)
    try:
        info = client.scheduler_info()
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        assert all(addr.startswith("tcp://127.0.0.1:") for addr in info["workers"])
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()


def test_worker_killed_mid_run_loses_nothing(reference):
    from grainstress.runners.distributed import make_client
    scene, ref = reference
    client = make_client(workers=2)
    killed = {}

    def kill_one_worker(res):
        if not killed:
            addr = sorted(client.scheduler_info()["workers"])[0]
            killed["addr"] = addr
            try:
                client.run(lambda: os._exit(1), workers=[addr], wait=False)
            except Exception:
                pass

    try:
        ds = grainstress.run(scene, client=client, on_batch=kill_one_worker).dataset
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    assert killed
    assert ds.attrs["realisations_completed"] == 320
    assert_same(ref, ds)
