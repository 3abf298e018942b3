"""2+1-D rows of ``python -m benchmarks kernels``: the q-model on W × W layers (``model.kind = "q3d"``).

The scene is :func:`layer_scene`: the square lattice (N = 4, each grain on the 2 × 2 below),
uniform q (four draws and four logarithms per grain), periodic, the histogram of w/<w> at the
bottom only, nothing else observed; every backend of the q3d registry entry, and beside them the
JAX ``lax.scan`` peer of the same scheme (:func:`benchmarks.peers.jax_scan_layers`, GPU only).
Timing as for the 2D rows (``kernel.run_batch`` after one warm-up batch, best of ``--repeat``); a
row is W² site-updates, so the rates are per grain.  CPU backends run proportionally fewer silos,
then fewer rows, so that at most ``--max-slow-sites`` site-updates run (times 4 for the compiled
ones).  Rows carry ``"model": "q3d"`` and the columns as ``WxW``.

Targets (issue 15, one H100/H200): float32 >= 300 G site-updates/s, float64 >= 150, on the
``layers`` shape of the gpu size: 64 silos of 1024 × 1024 × 1024, the issue's scale.
"""
from __future__ import annotations

from .shapes import LAYER_SHAPES


def layer_scene(silos, width, rows, precision, backend, device):
    """The 2+1-D benchmark scene (module docstring)."""
    import grainstress

    return grainstress.Scene.from_dict({
        "name": "bench-q3d", "silo": {"width": width, "height": rows},
        "model": {"kind": "q3d", "lattice": "square", "q": {"family": "uniform"}},
        "ensemble": {"realisations": silos, "seed": 1, "batch": silos},
        "observe": {"depths": [rows], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False},
        "run": {"backend": backend, "device": device, "precision": precision}})


def slow_layers(silos, width, rows, max_sites):
    """(silos, rows) of a CPU run: fewer silos first, then fewer rows (at least 2)."""
    per = width * width
    silos = max(1, min(silos, int(max_sites // (per * rows))))
    if silos * per * rows > max_sites:
        rows = max(2, int(max_sites // (silos * per)))
    return silos, rows


def _time_in_process(scene_of, backend, device, precision, shape, repeat, max_sites):
    from .shapes import time_kernel

    silos, width, rows = shape
    run_silos, run_rows = (silos, rows) if device != "cpu" else \
        slow_layers(silos, width, rows, max_sites * (4 if backend != "numpy" else 1))
    best, _ = time_kernel(scene_of(run_silos, width, run_rows, precision, backend, device), run_silos, repeat)
    return run_silos * run_rows / rows, best


def _time(scene_of, backend, device, precision, shape, repeat, max_sites):
    args = (scene_of, backend, device, precision, shape, repeat, max_sites)
    if backend == "taichi":   # Taichi holds one architecture per process: a fresh child per row
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(1) as pool:
            return pool.apply(_time_in_process, args)
    return _time_in_process(*args)


def model_rows(model: str, kind: str, scene_of, peer, shapes: dict, wanted, repeat: int, max_sites: float,
               devices, row, fmt, on_gpu: bool) -> list[dict]:
    """The rows of one 2+1-D model: every backend x device x precision of ``kind``'s registry entry on the
    layer ``shapes`` ({name: (silos, width, rows)}), scenes from ``scene_of`` (a module-level function, so
    that a Taichi child can take it), and on a GPU the JAX peer ``peer(silos, width, rows, precision,
    repeat)``; rows carry ``"model": model`` and the columns as ``WxW``."""
    from grainstress.models.registry import MODELS

    out = []

    def add(name, shape, backend, device, precision, silos, sec, err=None):
        silos_full, width, rows = shape
        r = row(name, (silos_full, width * width, rows), backend, device, precision, silos, sec, err)
        r.update(model=model, columns=f"{width}x{width}")
        out.append(r)
        print(f"{model} " + fmt(r), flush=True)

    for name, shape in shapes.items():
        for precision in ("float32", "float64"):
            for backend in [b for b in ("numpy", "warp", "taichi") if b in wanted and b in MODELS[kind].kernels]:
                for device in devices(backend):
                    try:
                        silos, sec = _time(scene_of, backend, device, precision, shape, repeat, max_sites)
                        add(name, shape, backend, device, precision, silos, sec)
                    except Exception as err:  # reported, not fatal (as the 2D rows)
                        add(name, shape, backend, device, precision, None, None, f"{type(err).__name__}: {err}")
            if "peers" in wanted and on_gpu:
                try:
                    add(name, shape, "jax-scan", "cuda", precision, shape[0], peer(*shape, precision, repeat))
                except Exception as err:
                    add(name, shape, "jax-scan", "cuda", precision, None, None, f"{type(err).__name__}: {err}")
    return out


def layer_rows(size: str, wanted, repeat: int, max_sites: float, devices, row, fmt, on_gpu: bool) -> list[dict]:
    """Time every q3d backend x device x precision, and the JAX peer on a GPU, on the size's layer shapes."""
    from . import peers

    return model_rows("q3d", "q3d", layer_scene, peers.jax_scan_layers, LAYER_SHAPES[size], wanted, repeat,
                      max_sites, devices, row, fmt, on_gpu)
