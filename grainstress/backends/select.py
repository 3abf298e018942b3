"""Choosing and building the kernel for a scene.

Backends are imported lazily, so that choosing one never initialises
another (and a Dask client never initialises CUDA).
"""
from __future__ import annotations

import importlib
import os
from functools import lru_cache

from grainstress.models.q.plan import QPlan, plan_from_scene
from grainstress.scene import Scene

# backend -> module holding ``QKernel``; new backends register here
BACKENDS = {
    "numpy": "grainstress.models.q.numpy",
    "warp": "grainstress.models.q.warp.kernel",
    "taichi": "grainstress.models.q.taichi.kernel",
}

# Section 2.5 effects of the q-model (``QPlan.features``) each backend's kernel implements, and the
# scene key that asks for each; a scene with an effect a backend lacks is refused on it, naming the key.
Q_FEATURE_KEYS = {
    "reflecting walls": "silo.boundary = 'reflecting'",
    "sandpile": "pile",
    "Edwards bias": "model.bias",
    "pressure profile": "observe.pressure",
}
Q_FEATURES = {
    "numpy": set(Q_FEATURE_KEYS),
    "warp": set(Q_FEATURE_KEYS),     # SWEEP and ROWS (models/q/warp/features.py); REG plans have none
    "taichi": set(Q_FEATURE_KEYS),   # sweep (two-pass emit/gather) and rows (models/q/taichi/physics.py)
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
        if feats:   # section 2.5 effects: only the backends that implement every one of them qualify
            backend = scene.run.backend
            lacking = feats - Q_FEATURES.get(backend, feats) if backend != "auto" else set()
            if lacking:
                keys = ", ".join(Q_FEATURE_KEYS[f] for f in sorted(lacking))
                able = [b for b in table if feats <= Q_FEATURES.get(b, set())]
                raise ValueError(f"run.backend: {backend!r} does not implement {keys}; "
                                 f"use one of {', '.join(able)} or 'auto'")
            table = {b: m for b, m in table.items() if feats <= Q_FEATURES.get(b, set())}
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
# backend -> module holding ``TKernel`` (the kernel of grainstress.models.tensorial.plan.TPlan)
TENSORIAL_BACKENDS = {
    "numpy": "grainstress.models.tensorial.numpy",
    "warp": "grainstress.models.tensorial.warp.kernel",
    "taichi": "grainstress.models.tensorial.taichi.kernel",
}


@lru_cache(maxsize=32)
def _tensorial_class(backend: str):
    return importlib.import_module(TENSORIAL_BACKENDS[backend]).TKernel


# -- the characteristics network (grainstress.models.characteristics.plan.CPlan) -------------
# backend -> module holding ``CKernel``
CHARACTERISTICS_BACKENDS = {
    "numpy": "grainstress.models.characteristics.numpy",
    "warp": "grainstress.models.characteristics.warp.kernel",
}


@lru_cache(maxsize=8)
def _characteristics_class(backend: str):
    return importlib.import_module(CHARACTERISTICS_BACKENDS[backend]).CKernel
