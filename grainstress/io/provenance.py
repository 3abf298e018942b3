"""Provenance recorded in every results file."""
from __future__ import annotations

import hashlib
import platform
import subprocess
from pathlib import Path

from grainstress._version import __version__


def git_revision() -> str:
    """The git revision of the grainstress checkout, or 'unknown' for an installed copy."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=5)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if out.returncode != 0:
        return "unknown"
    return out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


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
        "host": platform.node(),
    }
