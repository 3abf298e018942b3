"""Shared fixtures: small scenes built from dicts."""
from __future__ import annotations

import pytest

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


@pytest.fixture(scope="session")
def full(request) -> bool:
    """True under ``--full``: validation tests scale up their ensembles (for the GPU machine)."""
    return bool(request.config.getoption("--full"))


@pytest.fixture
def scene_factory():
    return make_scene
