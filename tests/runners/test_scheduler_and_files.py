"""Joining an existing scheduler (plain and TLS, on loopback), lazy backend imports in
the client, and results files that hold nothing but numbers and strings."""
import subprocess
import sys

import h5py
import numpy as np
import pytest

import grainstress

distributed = pytest.importorskip("distributed")


def _scene(scene_factory):
    return scene_factory(silo={"width": 32, "height": 16}, ensemble={"realisations": 96, "seed": 2, "batch": 32},
                         observe={"depths": [16], "histogram": {"bins": 8, "u_max": 4.0}})


def _same(a, b):
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_joining_an_existing_scheduler_by_address(scene_factory):
    from distributed import LocalCluster
    s = _scene(scene_factory)
    ref = grainstress.run(s).dataset
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None) as cluster:
        ds = grainstress.run(s, scheduler=cluster.scheduler_address).dataset
    _same(ref, ds)


def test_joining_a_tls_scheduler(scene_factory):
    pytest.importorskip("cryptography")           # Security.temporary() makes self-signed certificates
    from distributed import LocalCluster
    from distributed.security import Security
    sec = Security.temporary()
    s = _scene(scene_factory)
    ref = grainstress.run(s).dataset
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", protocol="tls://", security=sec,
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        ds = grainstress.run(s, scheduler=cluster.scheduler_address, security=sec).dataset
    _same(ref, ds)


def test_client_never_imports_warp_or_taichi(tmp_path):
    code = (
        "import sys, grainstress\n"
        "s = grainstress.Scene.from_dict({'silo': {'width': 16, 'height': 8}, 'ensemble': {'realisations': 40},"
        " 'run': {'backend': 'warp', 'device': 'cpu'}})\n"
        "if __name__ == '__main__':\n"
        "    res = grainstress.run(s, workers=1)\n"
        "    assert res.completed == 40\n"
        "    print('warp' in sys.modules, 'taichi' in sys.modules)\n")
    f = tmp_path / "client.py"
    f.write_text(code)
    r = subprocess.run([sys.executable, str(f)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip().splitlines()[-1] == "False False"


def test_results_file_holds_no_pickled_objects(scene_factory, tmp_path):
    grainstress.run(_scene(scene_factory), tmp_path / "r.h5")
    kinds = set()   # dtype kinds seen: numbers, and strings stored as variable-length UTF-8

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            kinds.add(obj.dtype.kind)
            assert obj.dtype.kind in "iufbS" or h5py.check_string_dtype(obj.dtype) is not None, name

    with h5py.File(tmp_path / "r.h5") as f:
        f.visititems(visit)
        for v in f.attrs.values():
            assert isinstance(v, (str, bytes, int, float, np.number, np.ndarray)), type(v)
