"""Provenance recorded in every results file."""
from __future__ import annotations

import hashlib
import platform

from grainstress.version import __version__, git_revision


def scene_hash(scene_toml: str) -> str:
    return hashlib.sha256(scene_toml.encode()).hexdigest()


_DISTRIBUTIONS = {"numpy": "numpy", "warp": "warp-lang", "taichi": "taichi"}


def backend_version(backend: str) -> str:
    """Installed version of the backend's package, read without importing it."""
    from importlib import metadata

    try:
        return metadata.version(_DISTRIBUTIONS.get(backend, backend))
    except metadata.PackageNotFoundError:
        return "unknown"


def provenance(scene, backend: str, device: str, effects: list[str]) -> dict:
    toml = scene.to_toml()
    return {
        "grainstress_version": __version__,
        "git_revision": git_revision(),
        "backend": backend,
        "backend_version": backend_version(backend),
        "device": device,
        "precision": scene.run.precision,
        "seed": scene.ensemble.seed,
        "scene_sha256": scene_hash(toml),
        "effects": effects,
        "python": platform.python_version(),
        # no "host": a results file is shared and archived, and the machine's name says nothing
        # about its numbers (backend, device and versions do)
    }
