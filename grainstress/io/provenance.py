"""Provenance recorded in every results file."""
from __future__ import annotations

import hashlib
import platform
import subprocess
from pathlib import Path

from .. import __version__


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


def provenance(scene, kernel, effects: list[str]) -> dict:
    toml = scene.to_toml()
    return {
        "grainstress_version": __version__,
        "git_revision": git_revision(),
        "backend": kernel.backend,
        "backend_version": getattr(kernel, "backend_version", __import__("numpy").__version__),
        "device": kernel.device,
        "precision": scene.run.precision,
        "seed": scene.ensemble.seed,
        "scene_sha256": scene_hash(toml),
        "effects": effects,
        "python": platform.python_version(),
        "host": platform.node(),
    }
