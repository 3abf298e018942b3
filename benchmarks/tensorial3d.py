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

from .layers import model_rows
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


def tensorial3d_rows(size: str, wanted, repeat: int, max_sites: float, devices, row, fmt,
                     on_gpu: bool | None = None) -> list[dict]:
    """Time every backend x device x precision of the 2+1-D tensorial model, and the JAX peer on a GPU
    (``on_gpu``; None: whether CUDA is present), on the size's layer shapes (:func:`.layers.model_rows`)."""
    from . import peers

    if on_gpu is None:
        from grainstress.backends.select import cuda_present
        on_gpu = cuda_present()
    return model_rows("tensorial3d", "three_leg_3d", tensorial3d_scene, peers.jax_scan_tensorial3d,
                      LAYER_SHAPES[size], wanted, repeat, max_sites, devices, row, fmt, on_gpu)
