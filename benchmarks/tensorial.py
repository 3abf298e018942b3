"""Tensorial rows of ``python -m benchmarks kernels``: every backend of the tensorial registry entry.

The scene is :func:`benchmarks.shapes.tensorial_scene` (random symmetric model, σzz histogram at
the bottom depth) on the ``narrow`` and ``wide`` shapes of the chosen size; timing as for the
q-model rows (``kernel.run_batch`` after one warm-up batch, best of ``--repeat``; CPU backends run
proportionally fewer silos).  Rows carry ``"model": "tensorial"``.  Where the Warp row fits in registers
(the ``reg`` scheme auto picks, ``models/tensorial/warp/register.py``), a ``warp[sweep]`` row times the
memory-resident sweep beside it; where auto runs the sweep but ``reg`` can be forced, a ``warp[reg]``
row times the register scheme beyond its automatic bound (``benchmarks.kernels.warp_variant`` forces
the scheme).
"""
from __future__ import annotations

from .shapes import TENSORIAL_SHAPES


def _variants(backend, precision, cols):
    """The backend, and beside "warp" the other of sweep/reg where the register scheme can run."""
    if backend != "warp":
        return [backend]
    from grainstress.models.tensorial.warp.register import FORCED_MAX_REGISTERS, fits

    if fits(precision, cols, False):
        return [backend, "warp[sweep]"]
    return [backend] + (["warp[reg]"] if fits(precision, cols, False, FORCED_MAX_REGISTERS) else [])


def tensorial_rows(shapes: dict, wanted, repeat: int, max_sites: float, devices, row, fmt) -> list[dict]:
    """Time every tensorial backend x device x precision on the tensorial shapes among ``shapes``."""
    from grainstress.models.registry import MODELS

    from .kernels import _time_grainstress   # here: kernels imports this module lazily too

    out = []
    for shape_name in [s for s in TENSORIAL_SHAPES if s in shapes]:
        shape = shapes[shape_name]
        for precision in ("float32", "float64"):
            for backend in [b for b in ("numpy", "warp", "taichi") if b in wanted and b in MODELS["three_leg"].kernels]:
                for device, variant in [(d, v) for d in devices(backend)
                                        for v in _variants(backend, precision, shape[1])]:
                    try:
                        silos, sec = _time_grainstress(variant, device, precision, shape, repeat, max_sites,
                                                       model="tensorial")
                        r = row(shape_name, shape, variant, device, precision, silos, sec)
                    except Exception as err:  # reported, not fatal (as the q-model rows)
                        r = row(shape_name, shape, variant, device, precision, None, None,
                                f"{type(err).__name__}: {err}")
                    r["model"] = "tensorial"
                    out.append(r)
                    print("tensorial " + fmt(r), flush=True)
    return out
