"""Shared fixtures: small scenes built from dicts."""
from __future__ import annotations

import os

import pytest

# Under pytest-xdist (the README's ``-n 2``) each worker keeps its own Taichi offline kernel cache: workers
# sharing one contend for its file lock, and Taichi then skips the cache with a warning on every kernel.
# (Taichi's ti.init reads any ti.cfg key from TI_<KEY>; set before any ti.init, inherited by child processes.)
if os.environ.get("PYTEST_XDIST_WORKER") and "TI_OFFLINE_CACHE_FILE_PATH" not in os.environ:
    os.environ["TI_OFFLINE_CACHE_FILE_PATH"] = os.path.join(
        os.path.expanduser("~"), ".cache", "taichi", f"ticache-{os.environ['PYTEST_XDIST_WORKER']}")

import grainstress


def make_scene(**sections) -> grainstress.Scene:
    """A small scene: 16 x 8 periodic silo, 10 realisations, NumPy backend, unless overridden."""
    base = {"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 10, "seed": 1},
            "run": {"backend": "numpy"}}
    for key, value in sections.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    return grainstress.Scene.from_dict(base)


def run_interrupted(scene, path, batches: int = 2) -> None:
    """Run ``scene`` into the results file ``path`` and interrupt it (KeyboardInterrupt, as Ctrl-C)
    after ``batches`` batches: the file then holds those batches, ready for ``resume=True``."""
    stop = {"n": 0}

    def interrupt(res):
        stop["n"] += 1
        if stop["n"] == batches:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        grainstress.run(scene, path, on_batch=interrupt)


def pytest_addoption(parser):
    parser.addoption("--full", action="store_true", default=False,
                     help="validation suite at full (GPU) size instead of the CI size")
    parser.addoption("--figures", default="",
                     help="tests/test_report.py: build only these report figures (comma-separated); the tests of "
                          "the others skip (for --full runs of a few figures on a GPU)")


@pytest.fixture(scope="session")
def full(request) -> bool:
    """True under ``--full``: validation tests scale up their ensembles (for the GPU machine)."""
    return bool(request.config.getoption("--full"))


@pytest.fixture
def scene_factory():
    return make_scene
