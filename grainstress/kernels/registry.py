"""Choosing and building the kernel for a scene.

Backends are imported lazily, so that choosing one never initialises
another (and a Dask client never initialises CUDA).
"""
from __future__ import annotations

import importlib
import os
from functools import lru_cache

from ..models.qmodel import QPlan, plan_from_scene
from ..scene import Scene

# backend -> module holding ``QKernel``; new backends register here
BACKENDS = {
    "numpy": "grainstress.kernels.numpy.qmodel",
}

# The CPU backend that measured fastest on the narrow-silo benchmark
# (benchmarks/RESULTS.md).  Until the compiled backends land, the reference.
FASTEST_CPU = "numpy"


def cuda_present() -> bool:
    """A CUDA device is visible (checked without initialising any runtime)."""
    if os.environ.get("CUDA_VISIBLE_DEVICES", None) in ("", "-1"):
        return False
    return os.path.exists("/dev/nvidia0") or os.path.exists("/dev/nvidiactl")


def resolve(scene: Scene) -> tuple[str, str]:
    """(backend, device) for ``run.backend``/``run.device``, resolving ``auto``."""
    backend, device = scene.run.backend, scene.run.device
    if device == "auto":
        device = "cuda" if cuda_present() and backend in ("auto", "warp", "taichi") else "cpu"
    if backend == "auto":
        backend = "warp" if device == "cuda" and "warp" in BACKENDS else FASTEST_CPU
    if backend == "numpy" and device == "cuda":
        raise ValueError("run.device: the numpy backend runs on the CPU only, got 'cuda'")
    if backend not in BACKENDS:
        raise ValueError(f"run.backend: {backend!r} is not available in this build; available: "
                         f"{', '.join(sorted(BACKENDS))}")
    return backend, device


@lru_cache(maxsize=32)
def _kernel_class(backend: str):
    return importlib.import_module(BACKENDS[backend]).QKernel


def make_kernel(scene: Scene, plan: QPlan | None = None):
    """A kernel specialised on the scene (kernels are cached on the plan by each backend)."""
    backend, device = resolve(scene)
    plan = plan or plan_from_scene(scene)
    cls = _kernel_class(backend)
    return cls(plan) if backend == "numpy" else cls(plan, device=device)
