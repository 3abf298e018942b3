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
    "warp": "grainstress.kernels.warp.qmodel",
    "taichi": "grainstress.kernels.taichi.qmodel",
}

# The CPU backend that measured fastest on the narrow-silo benchmark on this
# project's 2-core machines (benchmarks/RESULTS.md): Taichi's multi-threaded
# CPU sweep, 7.3x (float32) and 11.5x (float64) the NumPy reference; Warp's
# CPU backend is single-threaded.
FASTEST_CPU = "taichi"


def cuda_present() -> bool:
    """A CUDA device is visible (checked without initialising any runtime)."""
    if os.environ.get("CUDA_VISIBLE_DEVICES", None) in ("", "-1"):
        return False
    return os.path.exists("/dev/nvidia0") or os.path.exists("/dev/nvidiactl")


def resolve(scene: Scene) -> tuple[str, str]:
    """(backend, device) for ``run.backend``/``run.device``, resolving ``auto``.

    A backend qualifies when it has a kernel for the scene's model (the tables
    below); ``auto`` is the first GPU backend on CUDA, else the fastest CPU one.
    """
    table = _table(scene.model.kind)
    if scene.model.kind == "q":
        feats = plan_from_scene(scene).features()
        if feats:   # section 2.5 effects exist on the NumPy reference only (so far)
            backend, device = scene.run.backend, scene.run.device
            if backend not in ("auto", "numpy"):
                raise ValueError(f"run.backend: {backend!r} does not implement {', '.join(sorted(feats))} yet; "
                                 "use 'numpy' or 'auto'")
            if device == "cuda":
                raise ValueError(f"run.device: {', '.join(sorted(feats))} run on the CPU (numpy) only, got 'cuda'")
            return "numpy", "cpu"
    return _resolve(scene, table)


def _resolve(scene: Scene, table: dict) -> tuple[str, str]:
    backend, device = scene.run.backend, scene.run.device
    gpu = [b for b in ("warp", "taichi") if b in table]
    if device == "auto":
        device = "cuda" if cuda_present() and (backend in gpu or (backend == "auto" and gpu)) else "cpu"
    if backend == "auto":
        backend = gpu[0] if device == "cuda" else (FASTEST_CPU if FASTEST_CPU in table else "numpy")
    if backend == "numpy" and device == "cuda":
        raise ValueError("run.device: the numpy backend runs on the CPU only, got 'cuda'")
    if backend not in table:
        raise ValueError(f"run.backend: {backend!r} has no kernel for model.kind = {scene.model.kind!r} in this "
                         f"build; available: {', '.join(sorted(table))}")
    return backend, device


def _table(kind: str) -> dict:
    if kind == "q":
        return BACKENDS
    if kind == "characteristics":
        return CHARACTERISTICS_BACKENDS
    return TENSORIAL_BACKENDS


@lru_cache(maxsize=32)
def _kernel_class(backend: str):
    return importlib.import_module(BACKENDS[backend]).QKernel


def make_kernel(scene: Scene, plan: QPlan | None = None):
    """A kernel specialised on the scene (kernels are cached on the plan by each backend)."""
    backend, device = resolve(scene)
    plan = plan or plan_from_scene(scene)
    cls = _tensorial_class(backend) if getattr(plan, "tensorial", False) else _kernel_class(backend)
    cls = _characteristics_class(backend) if getattr(plan, "characteristics", False) else cls
    return cls(plan) if backend == "numpy" else cls(plan, device=device)


# -- tensorial models (three_leg, de_gennes and its presets) ---------------------------
# backend -> module holding ``TKernel`` (the kernel of grainstress.models.tensorial.TPlan)
TENSORIAL_BACKENDS = {
    "numpy": "grainstress.kernels.numpy.tensorial",
}


@lru_cache(maxsize=32)
def _tensorial_class(backend: str):
    return importlib.import_module(TENSORIAL_BACKENDS[backend]).TKernel


# -- the characteristics network (grainstress.models.characteristics.CPlan) -------------
# backend -> module holding ``CKernel``
CHARACTERISTICS_BACKENDS = {
    "numpy": "grainstress.kernels.numpy.characteristics",
    "warp": "grainstress.kernels.warp.characteristics",
}


@lru_cache(maxsize=8)
def _characteristics_class(backend: str):
    return importlib.import_module(CHARACTERISTICS_BACKENDS[backend]).CKernel
