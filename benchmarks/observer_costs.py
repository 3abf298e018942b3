"""What each observer costs in the kernel (issue 19): ``python -m benchmarks.observer_costs``.

The every-observer scene of :mod:`benchmarks.endtoend` runs far below the bare kernel; this times one
``run_batch`` (after a warm-up batch of the same size: the compile and the buffers' allocation) of the bench scene
(:func:`benchmarks.shapes.bench_scene`, open sides) with no observer, with each observer of
:func:`benchmarks.endtoend.every_observer` alone, and with all of them, so that the ratio to the bare
batch says where the time goes.  The batch includes the summaries' download (what the runner pays).

    python -m benchmarks.observer_costs --device cuda --shape 4096,1024,1024 --phases --out DIR   # DIR/observer_costs.md
    python -m benchmarks.observer_costs ... --tile-strip 16     # TILE strips of 16 columns (fewer registers)
    python -m benchmarks.observer_costs ... --scheme rows --rows-strip-calls 8   # ROWS, 32-column strips
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from .endtoend import every_observer
from .shapes import bench_scene


def variants(rows: int) -> dict:
    """Observer name -> the scene overrides that turn it on alone (None: every observer)."""
    depths = sorted({max(1, rows // 16), max(1, rows // 4), max(1, rows // 2), rows})
    at = {"observe.depths": depths}
    return {
        "none": {},
        "histogram": {**at, "observe.histogram": {"bins": 64, "u_max": 8.0}},
        "profile": {"observe.profile": True},
        "response (3 samples)": {**at, "observe.response": {"depths": depths, "samples": 3}},
        "correlation": {**at, "observe.correlation": {"max_lag": 16}},
        "pressure": {**at, "observe.pressure": True},
        "outflow": {"observe.outflow": True},
        "fields": {**at, "observe.fields": True},
        "every": None,
    }


def time_batch(scene, realisations: int, phases: bool = False) -> tuple[float, str, dict]:
    """Seconds of one run_batch of ``realisations`` (after a warm-up batch of the same size, which compiles the
    kernel and allocates its buffers), the kernel's scheme and, with ``phases``, the seconds per phase of a
    further batch on the same kernel (Warp kernels with ``phase_times``: each phase synchronised)."""
    from grainstress.models.registry import make_kernel, plan_from_scene

    k = make_kernel(scene, plan_from_scene(scene))
    k.run_batch(0, realisations)
    t0 = time.perf_counter()
    k.run_batch(0, realisations)
    t = time.perf_counter() - t0
    times = {}
    if phases and hasattr(k, "phase_times"):
        k.phase_times = {}
        k.run_batch(0, realisations)
        times = dict(k.phase_times)
    return t, f"{getattr(k, 'backend', '?')}/{getattr(getattr(k, 'spec', None), 'scheme', '-')}", times


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.observer_costs", description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--backend", default="warp")
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--shape", default="64,256,256", help="realisations,columns,rows of the batch")
    ap.add_argument("--only", default="", help="comma-separated observer names (default: all)")
    ap.add_argument("--phases", action="store_true", help="also each batch phase's ms (a synchronised run)")
    ap.add_argument("--tile-strip", type=int, default=0,
                    help="the q-model TILE strips' maximum columns (default: QKernel.tile_strip_max_columns)")
    ap.add_argument("--tile-rows", type=int, default=0,
                    help="TILE rows per launch (odd; default: QKernel.tile_rows_per_launch, the same bits for any)")
    ap.add_argument("--rows-strip-calls", type=int, default=0,
                    help="Philox blocks per ROWS strip (default: QKernel.rows_strip_calls; 8 = 32 float32 columns)")
    ap.add_argument("--scheme", default="", help="GRAINSTRESS_WARP_SCHEME for every variant (default: auto)")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    if a.scheme:
        os.environ["GRAINSTRESS_WARP_SCHEME"] = a.scheme
    from grainstress.models.q.warp.kernel import QKernel

    for attr, value in (("tile_rows_per_launch", a.tile_rows), ("tile_strip_max_columns", a.tile_strip),
                        ("rows_strip_calls", a.rows_strip_calls)):
        if value:
            setattr(QKernel, attr, value)
    R, W, H = (int(v) for v in a.shape.split(","))
    base = bench_scene(R, W, H, a.precision, a.backend, a.device).replace(**{"silo.boundary": "open"})
    rows = []
    bare = None
    for name, kw in variants(H).items():
        if a.only and name.split(" ")[0] not in a.only.split(","):
            continue
        sc = every_observer(base, H) if kw is None else base.replace(**kw)
        t, scheme, phases = time_batch(sc, R, a.phases)
        bare = t if name == "none" else bare
        rows.append({"observer": name, "seconds": t, "gs": R * W * H / t / 1e9, "scheme": scheme,
                     "over_bare": t / bare if bare else None, "phases": phases})
        print(f"{name:22s} {t * 1e3:9.2f} ms  {rows[-1]['gs']:9.3f} G/s  {scheme}"
              + (f"  x{t / bare:.2f}" if bare else "")
              + "".join(f"  {k} {v * 1e3:.1f}" for k, v in phases.items()), flush=True)
    if a.out:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "observer_costs.json").write_text(json.dumps({"shape": [R, W, H], "device": a.device,
                                                               "precision": a.precision, "rows": rows}, indent=1))
        md = [f"{R} x {W} x {H}, {a.backend} {a.device} {a.precision}: one run_batch", "",
              "| observer | ms | G/s | scheme | × bare | phases (ms) |", "| --- | --- | --- | --- | --- | --- |"]
        md += [f"| {r['observer']} | {r['seconds'] * 1e3:.2f} | {r['gs']:.3g} | {r['scheme']} | "
               + (f"{r['over_bare']:.2f}" if r["over_bare"] else "–") + " | "
               + ", ".join(f"{k} {v * 1e3:.1f}" for k, v in r["phases"].items()) + " |" for r in rows]
        (a.out / "observer_costs.md").write_text("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
