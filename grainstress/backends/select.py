"""Backend and device selection, the one place where ``auto`` is resolved and CUDA is detected.

Nothing here imports a backend: CUDA is detected from the device nodes, so that choosing a backend
never initialises another (and a Dask client never initialises CUDA).  Which backends a model has
is the model registry's business (:mod:`grainstress.models.registry`); this module only chooses
among them.
"""
from __future__ import annotations

import os

GPU_BACKENDS = ("warp", "taichi")
"""Backends with a CUDA device, in the order ``auto`` prefers them on a GPU."""

# The CPU backend that measured fastest on the narrow-silo benchmark on this project's 2-core
# machines (benchmarks/RESULTS.md): Taichi's multi-threaded CPU sweep; Warp's CPU backend is
# single-threaded.
FASTEST_CPU = "taichi"


def cuda_present() -> bool:
    """A CUDA device is visible (checked without initialising any runtime)."""
    if os.environ.get("CUDA_VISIBLE_DEVICES", None) in ("", "-1"):
        return False
    return os.path.exists("/dev/nvidia0") or os.path.exists("/dev/nvidiactl")


def choose(backend: str, device: str, available, kind: str) -> tuple[str, str]:
    """(backend, device) for the scene's ``run.backend``/``run.device`` among ``available`` backends.

    ``auto`` is the first GPU backend on CUDA, else the fastest CPU one (else NumPy).
    """
    gpu = [b for b in GPU_BACKENDS if b in available]
    if device == "auto":
        device = "cuda" if cuda_present() and (backend in gpu or (backend == "auto" and gpu)) else "cpu"
    if backend == "auto":
        backend = gpu[0] if device == "cuda" else (FASTEST_CPU if FASTEST_CPU in available else "numpy")
    if backend == "numpy" and device == "cuda":
        raise ValueError("run.device: the numpy backend runs on the CPU only, got 'cuda'")
    if backend not in available:
        raise ValueError(f"run.backend: {backend!r} has no kernel for model.kind = {kind!r} in this "
                         f"build; available: {', '.join(sorted(available))}")
    return backend, device
