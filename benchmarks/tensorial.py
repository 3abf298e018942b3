"""Tensorial rows of ``python -m benchmarks kernels``: every backend of ``TENSORIAL_BACKENDS``.

The scene is :func:`benchmarks.shapes.tensorial_scene` (random symmetric model, σzz histogram at
the bottom depth) on the ``narrow`` and ``wide`` shapes of the chosen size; timing as for the
q-model rows (``kernel.run_batch`` after one warm-up batch, best of ``--repeat``; CPU backends run
proportionally fewer silos).  Rows carry ``"model": "tensorial"``.
"""
from __future__ import annotations

import time

from .shapes import TENSORIAL_SHAPES, tensorial_scene


def _time(backend, device, precision, shape, repeat, max_sites):
    if backend == "taichi":
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(1) as pool:
            return pool.apply(_time_in_process, (backend, device, precision, shape, repeat, max_sites))
    return _time_in_process(backend, device, precision, shape, repeat, max_sites)


def _time_in_process(backend, device, precision, shape, repeat, max_sites):
    from grainstress.kernels.registry import make_kernel

    from .kernels import slow_size

    silos, cols, rows = shape
    full_rows = rows
    if device == "cpu":
        silos, rows = slow_size(silos, cols, rows, max_sites * (4 if backend != "numpy" else 1))
    kernel = make_kernel(tensorial_scene(silos, cols, rows, precision, backend, device))
    kernel.run_batch(0, min(silos, 64))          # compile
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        kernel.run_batch(0, silos)
        best = min(best, time.perf_counter() - t0)
    return silos * rows / full_rows, best


def tensorial_rows(shapes: dict, wanted, repeat: int, max_sites: float, devices, row, fmt) -> list[dict]:
    """Time every tensorial backend x device x precision on the tensorial shapes among ``shapes``."""
    from grainstress.kernels.registry import TENSORIAL_BACKENDS

    out = []
    for shape_name in [s for s in TENSORIAL_SHAPES if s in shapes]:
        shape = shapes[shape_name]
        for precision in ("float32", "float64"):
            for backend in [b for b in ("numpy", "warp", "taichi") if b in wanted and b in TENSORIAL_BACKENDS]:
                for device in devices(backend):
                    try:
                        silos, sec = _time(backend, device, precision, shape, repeat, max_sites)
                        r = row(shape_name, shape, backend, device, precision, silos, sec)
                    except Exception as err:  # reported, not fatal (as the q-model rows)
                        r = row(shape_name, shape, backend, device, precision, None, None,
                                f"{type(err).__name__}: {err}")
                    r["model"] = "tensorial"
                    out.append(r)
                    print("tensorial " + fmt(r), flush=True)
    return out
