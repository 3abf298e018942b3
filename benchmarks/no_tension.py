"""What the no-tension rules (``model.no_tension``, issue 17 §4) cost: ``python -m benchmarks no-tension``.

The scene: the three-leg model of fig. ``histo3leg`` at p_M = 1 (p uniform on [0, 1] per grain, tan ψ = 1,
periodic), σzz/σxz histograms at the bottom row only, optionally the point response (``--response``:
the tangent response channel, which takes the loaded channel's decisions).  Each backend x device x
rule is timed through ``kernel.run_batch`` as in ``python -m benchmarks kernels`` (one warm-up batch
that compiles, then best of ``--repeat``, the three rules interleaved); NumPy runs ``--numpy-silos`` silos (the rate is per site).  The
cost of a rule is its wall time over the rule-free one of the same backend in the same run.  Output:
``no_tension.json`` and ``no_tension.md`` in ``--out``, and the table on stdout.
"""
from __future__ import annotations

import json
import platform
from pathlib import Path

from .shapes import time_kernel
from .timing import best_of

RULES = ("off", "open_legs", "arch")


def scene(silos, columns, rows, precision, backend, device, rule, response):
    import grainstress

    observe = {"depths": [rows], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False}
    if response:
        observe["response"] = {"depths": [rows], "samples": 0}
    return grainstress.Scene.from_dict({
        "name": "bench-no-tension", "silo": {"width": columns, "height": rows},
        "model": {"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 1.0}, "no_tension": rule},
        "ensemble": {"realisations": silos, "seed": 1, "batch": silos},
        "observe": observe, "run": {"backend": backend, "device": device, "precision": precision}})


def run_no_tension(args):
    from grainstress.backends.select import cuda_present

    rows = []
    backends = args.backends.split(",")
    devices = ["cpu"] + (["cuda"] if cuda_present() else [])
    for backend in backends:
        for device in (["cpu"] if backend == "numpy" else devices):
            silos = args.numpy_silos if backend == "numpy" else args.silos
            kernels = {}
            for rule in RULES:      # build and warm up (compile) every rule's kernel first
                sc = scene(silos, args.columns, args.rows, args.precision, backend, device, rule, args.response)
                kernels[rule] = time_kernel(sc, silos, 1)[1]
            best = {rule: float("inf") for rule in RULES}
            for _ in range(args.repeat):     # interleaved, so that a drifting machine load hits every rule alike
                for rule, k in kernels.items():
                    best[rule] = min(best[rule], best_of(lambda: k.run_batch(0, silos), 1))
            sites = silos * args.columns * args.rows
            for rule in RULES:
                rows.append({"backend": backend, "device": device, "rule": rule, "silos": silos,
                             "columns": args.columns, "rows": args.rows, "precision": args.precision,
                             "response": args.response, "seconds": best[rule],
                             "Msites_per_s": sites / best[rule] / 1e6, "cost": best[rule] / best["off"]})
                print(f"{backend:6s} {device:4s} {rule:9s} {sites / best[rule] / 1e6:9.1f} M site-updates/s  "
                      f"x{best[rule] / best['off']:.2f}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"machine": platform.platform(), "processor": platform.processor(), "args": vars(args)}
    (out / "no_tension.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    lines = ["| backend | device | rule | M site-updates/s | time / rule off |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {r['backend']} | {r['device']} | {r['rule']} | {r['Msites_per_s']:.1f} | {r['cost']:.2f} |"
              for r in rows]
    (out / "no_tension.md").write_text("\n".join(lines) + "\n")
    return rows
