"""2+1-D tensorial rows of ``python -m benchmarks kernels`` (``--models tensorial3d``).

The scene is :func:`tensorial3d_scene`: the three-leg model on square layers (a vertical leg and
4 inclined ones, ``model.kind = "three_leg_3d"``), p uniform on [0, 0.5] per grain (one Philox
draw per grain, carried with the state), tan ψ = 1, periodic, the σzz histogram at the bottom only,
nothing else observed; every backend of the registry entry, on the layer shapes of the size
(:data:`benchmarks.shapes.LAYER_SHAPES`, the 2+1-D q-model's: gpu 64 × 1024³ and 1024 × 256³).
Timing as for the 2D rows (``kernel.run_batch`` after one warm-up batch, best of ``--repeat``); a row
is W² site-updates, so the rates are per grain; CPU backends run fewer silos, then fewer rows (at most
``--max-slow-sites``, times 4 for the compiled ones).  Rows carry ``"model": "tensorial3d"``.  Beside
them, on a GPU and with ``peers`` among ``--backends``, the JAX ``lax.scan`` peer of the same scheme
(:func:`benchmarks.peers.jax_scan_tensorial3d`, backend ``jax-scan``; its p draws are ``jax.random``'s).

Target (issue 15, one H100/H200): float32 >= 100 G site-updates/s.  The Warp step streams a layer
once per row, 32 bytes per grain in float32 with the drawn p (24 without), so the H100's 3.35 TB/s
bounds it near 105 G/s unless the caches serve the parents' reads and the children's writes.
"""
from __future__ import annotations

from .layers import slow_layers
from .shapes import LAYER_SHAPES


def tensorial3d_scene(silos, width, rows, precision, backend, device):
    """The 2+1-D tensorial benchmark scene (module docstring)."""
    import grainstress

    return grainstress.Scene.from_dict({
        "name": "bench-tensorial3d", "silo": {"width": width, "height": rows},
        "model": {"kind": "three_leg_3d", "lattice": "square", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 0.5}},
        "ensemble": {"realisations": silos, "seed": 1, "batch": silos},
        "observe": {"depths": [rows], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False},
        "run": {"backend": backend, "device": device, "precision": precision}})


def _time_in_process(backend, device, precision, shape, repeat, max_sites):
    from .shapes import time_kernel

    silos, width, rows = shape
    run_silos, run_rows = (silos, rows) if device != "cpu" else \
        slow_layers(silos, width, rows, max_sites * (4 if backend != "numpy" else 1))
    best, _ = time_kernel(tensorial3d_scene(run_silos, width, run_rows, precision, backend, device), run_silos, repeat)
    return run_silos * run_rows / rows, best


def _time(backend, device, precision, shape, repeat, max_sites):
    if backend == "taichi":   # Taichi holds one architecture per process: a fresh child per row
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(1) as pool:
            return pool.apply(_time_in_process, (backend, device, precision, shape, repeat, max_sites))
    return _time_in_process(backend, device, precision, shape, repeat, max_sites)


def tensorial3d_rows(size: str, wanted, repeat: int, max_sites: float, devices, row, fmt,
                     on_gpu: bool | None = None) -> list[dict]:
    """Time every backend x device x precision of the 2+1-D tensorial model, and the JAX peer on a GPU
    (``on_gpu``; None: whether CUDA is present), on the size's layer shapes."""
    from grainstress.models.registry import MODELS

    from . import peers

    if on_gpu is None:
        from grainstress.backends.select import cuda_present
        on_gpu = cuda_present()
    out = []

    def add(name, shape, backend, device, precision, silos, sec, err=None):
        silos_full, width, rows = shape
        r = row(name, (silos_full, width * width, rows), backend, device, precision, silos, sec, err)
        r.update(model="tensorial3d", columns=f"{width}x{width}")
        out.append(r)
        print("tensorial3d " + fmt(r), flush=True)

    for name, shape in LAYER_SHAPES[size].items():
        for precision in ("float32", "float64"):
            for backend in [b for b in ("numpy", "warp", "taichi") if b in wanted and b in MODELS["three_leg_3d"].kernels]:
                for device in devices(backend):
                    try:
                        silos, sec = _time(backend, device, precision, shape, repeat, max_sites)
                        add(name, shape, backend, device, precision, silos, sec)
                    except Exception as err:  # reported, not fatal (as the 2D rows)
                        add(name, shape, backend, device, precision, None, None, f"{type(err).__name__}: {err}")
            if "peers" in wanted and on_gpu:
                try:
                    sec = peers.jax_scan_tensorial3d(*shape, precision, repeat)
                    add(name, shape, "jax-scan", "cuda", precision, shape[0], sec)
                except Exception as err:
                    add(name, shape, "jax-scan", "cuda", precision, None, None, f"{type(err).__name__}: {err}")
    return out
