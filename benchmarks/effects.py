"""What each effect costs: the benchmark scene with one effect (or observable) added at a time.

Every row is the q-model benchmark scene (:func:`benchmarks.shapes.bench_scene`: N = 2 uniform q,
periodic, histogram at the bottom depth only) with one change, timed through ``kernel.run_batch``
as in ``python -m benchmarks kernels`` (warm-up batch, best of ``--repeat``).  The cost is the
ratio of wall times against the base row of the same run, so that only effects compiled in are
paid for (a base-like ratio means the effect is free).  For the Warp kernels one more batch then
runs with ``phase_times`` on (a device synchronisation after each phase) and the row reports where
its time went: the row kernels, the per-row reductions, the per-depth reductions, the download of
the granule summaries to the host and their assembly (``phases`` in effects.json, ms).  The sandpile is not a row: its base must
fit in the silo (width >= 2·height at 45°), so it cannot share the narrow shape.
"""
from __future__ import annotations

import json
import platform
import time
from pathlib import Path

from .shapes import time_kernel

# name -> changes to the benchmark scene's dict (dotted keys)
EFFECTS = {
    "base (histogram at the bottom)": {},
    "fixed q (no random number)": {"model.q": {"family": "fixed"}},
    "philox4x32-7": {"run.rng": "philox4x32-7"},
    "profile at every depth": {"observe.profile": True},
    "point response": {"observe.response": {"samples": 0}},
    "correlation C(x) at the bottom": {"observe.correlation": {"max_lag": 8}},
    "random overload": {"load.overload": {"kind": "random", "A0": 0.5, "mean": 1.0}},
    "open sides + outflow": {"silo.boundary": "open", "observe.outflow": True},
    "reflecting walls": {"silo.boundary": "reflecting"},
    "Edwards bias": {"model.q": {"family": "fixed"}, "model.bias": {"V0": 0.3, "noise": 0.3}},
    "pressure profile at the bottom": {"observe.pressure": True},
    "N = 3 legs": {"model.legs": 3},
}


def _scene(silos, cols, rows, precision, backend, device, changes):
    import grainstress

    from .shapes import bench_scene

    d = bench_scene(silos, cols, rows, precision, backend, device).to_dict()
    for dotted, value in changes.items():
        node = d
        *head, last = dotted.split(".")
        for k in head:
            node = node.setdefault(k, {})
        node[last] = value
    return grainstress.Scene.from_dict(d)


def _time(scene, silos, repeat):
    best, kernel = time_kernel(scene, silos, repeat)
    return best, getattr(getattr(kernel, "spec", None), "scheme", ""), _phases(kernel, silos)


def _phases(kernel, silos):
    """{phase: ms} of one more batch with the kernel's ``phase_times`` on (Warp QKernel only), else {}."""
    if not hasattr(kernel, "phase_times") or not hasattr(kernel, "_phase"):
        return {}
    kernel.phase_times = {}
    try:
        kernel.run_batch(0, silos)
        return {k: round(v * 1e3, 3) for k, v in kernel.phase_times.items()}
    finally:
        kernel.phase_times = None


def _fmt_phases(phases: dict) -> str:
    return ", ".join(f"{k} {v:.1f}" for k, v in phases.items())


def run_effects(args):
    from grainstress.backends.select import cuda_present
    from grainstress.models.registry import resolve

    silos, cols, rows = args.silos, args.columns, args.rows
    device = args.device or ("cuda" if cuda_present() else "cpu")
    out_rows, base = [], None
    for name, changes in EFFECTS.items():
        sc = _scene(silos, cols, rows, args.precision, args.backend, device, changes)
        backend, dev = resolve(sc)
        sec, scheme, phases = _time(sc, silos, args.repeat)
        base = base or sec
        r = {"effect": name, "backend": backend, "device": dev, "scheme": scheme, "seconds": sec,
             "site_updates_per_s": silos * cols * rows / sec, "cost": sec / base, "phases": phases}
        out_rows.append(r)
        split = f"  [{_fmt_phases(phases)} ms]" if phases else ""
        print(f"{name:34s} {backend}/{dev} {scheme:6s} {r['site_updates_per_s'] / 1e9:8.3f} G/s  x{r['cost']:.2f}"
              + split, flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"shape": [silos, cols, rows], "precision": args.precision, "host": platform.node(),
            "time": time.strftime("%Y-%m-%d %H:%M:%S")}
    (out / "effects.json").write_text(json.dumps({"meta": meta, "rows": out_rows}, indent=1))
    lines = [f"# What each effect costs ({silos} × {cols} × {rows}, {args.precision})", "",
             "| effect | backend | scheme | G site-updates/s | wall time / base | phases (ms, one more batch) |",
             "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {r['effect']} | {r['backend']} ({r['device']}) | {r['scheme']} | "
              f"{r['site_updates_per_s'] / 1e9:.3f} | {r['cost']:.2f} | "
              f"{_fmt_phases(r['phases'])} |" for r in out_rows]
    (out / "effects.md").write_text("\n".join(lines) + "\n")
    print((out / "effects.md").read_text())
