"""Kernel benchmark: site-updates/s and ns/site for every backend x device x precision.

grainstress kernels are timed through ``kernel.run_batch`` (what the runner
calls: launch, on-device histogram at the bottom depth, and the copy of the
per-granule summaries back to the host), after one warm-up batch that
compiles the kernels.  The best of ``--repeat`` runs is reported.  CPU
backends too slow for the full GPU shape run a proportionally smaller
number of silos (the column "silos run"); rates are per site either way.
"""
from __future__ import annotations

import json
import platform
import time
from pathlib import Path

from .shapes import SHAPES, bench_scene

MAX_SLOW_SITES = 2e8  # cap on site-updates for numpy-speed runs (~10 s each)


def _devices(backend):
    if backend == "numpy":
        return ["cpu"]
    from grainstress.kernels.registry import cuda_present
    devs = ["cpu"]
    if cuda_present():
        devs.append("cuda")
    return devs


def _time_grainstress(backend, device, precision, shape, repeat):
    if backend == "taichi":
        # Taichi holds one architecture per process: every (device, precision) runs in a fresh child
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(1) as pool:
            return pool.apply(_time_in_process, (backend, device, precision, shape, repeat))
    return _time_in_process(backend, device, precision, shape, repeat)


def _time_in_process(backend, device, precision, shape, repeat):
    from grainstress.kernels.registry import make_kernel

    silos, cols, rows = shape
    if device == "cpu":
        cap = int(MAX_SLOW_SITES * (4 if backend != "numpy" else 1) // (cols * rows))
        silos = max(1, min(silos, cap))
    scene = bench_scene(silos, cols, rows, precision, backend, device)
    kernel = make_kernel(scene)
    kernel.run_batch(0, min(silos, 64))          # compile
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        kernel.run_batch(0, silos)
        best = min(best, time.perf_counter() - t0)
    return silos, best


def _time_peer(name, precision, shape, repeat, on_gpu):
    from . import peers

    silos, cols, rows = shape
    if name == "numpy-plain":
        silos = max(1, min(silos, int(MAX_SLOW_SITES // (cols * rows))))
        return silos, peers.numpy_plain(silos, cols, rows, precision)
    if not on_gpu:
        return None
    fn = {"jax-scan": peers.jax_scan, "cupy": peers.cupy_loop}[name]
    return silos, fn(silos, cols, rows, precision, repeat)


def run_kernels(args):
    from grainstress.kernels.registry import BACKENDS, cuda_present

    size = args.size or ("gpu" if cuda_present() else "cpu")
    wanted = args.backends.split(",")
    rows_out = []
    for shape_name, shape in SHAPES[size].items():
        for precision in ("float32", "float64"):
            for backend in [b for b in ("numpy", "warp", "taichi") if b in wanted and b in BACKENDS]:
                for device in _devices(backend):
                    try:
                        silos, sec = _time_grainstress(backend, device, precision, shape, args.repeat)
                    except Exception as err:  # a backend/device that cannot run here is reported, not fatal
                        rows_out.append(_row(shape_name, shape, backend, device, precision, None, None, str(err)))
                        continue
                    rows_out.append(_row(shape_name, shape, backend, device, precision, silos, sec))
                    print(_fmt(rows_out[-1]), flush=True)
            if "peers" in wanted:
                for peer in ("numpy-plain", "jax-scan", "cupy"):
                    try:
                        r = _time_peer(peer, precision, shape, args.repeat, cuda_present())
                    except Exception as err:
                        rows_out.append(_row(shape_name, shape, peer, "gpu" if peer != "numpy-plain" else "cpu",
                                             precision, None, None, f"{type(err).__name__}: {err}"))
                        continue
                    if r is not None:
                        dev = "cpu" if peer == "numpy-plain" else "cuda"
                        rows_out.append(_row(shape_name, shape, peer, dev, precision, r[0], r[1]))
                        print(_fmt(rows_out[-1]), flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"size": size, "host": platform.node(), "cpu": platform.processor() or platform.machine(),
            "gpu": _gpu_name(), "time": time.strftime("%Y-%m-%d %H:%M:%S")}
    (out / "kernels.json").write_text(json.dumps({"meta": meta, "rows": rows_out}, indent=1))
    (out / "kernels.md").write_text(_markdown(meta, rows_out))
    print((out / "kernels.md").read_text())


def _row(shape_name, shape, backend, device, precision, silos, sec, error=None):
    silos_full, cols, rows = shape
    r = {"shape": shape_name, "silos": silos_full, "columns": cols, "rows": rows, "backend": backend,
         "device": device, "precision": precision, "silos_run": silos, "seconds": sec, "error": error}
    if sec:
        sites = silos * cols * rows
        r["site_updates_per_s"] = sites / sec
        r["ns_per_site"] = sec / sites * 1e9
    return r


def _fmt(r):
    if r.get("error"):
        return f"{r['shape']:7s} {r['backend']:12s} {r['device']:5s} {r['precision']:8s} ERROR {r['error'][:80]}"
    return (f"{r['shape']:7s} {r['backend']:12s} {r['device']:5s} {r['precision']:8s} "
            f"{r['site_updates_per_s'] / 1e9:9.3f} G/s  {r['ns_per_site']:9.3f} ns/site  (silos run {r['silos_run']})")


def _gpu_name():
    try:
        import subprocess
        out = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                             text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _markdown(meta, rows):
    lines = [f"# Kernel benchmark ({meta['size']} sizes)", "",
             f"host {meta['host']}, cpu {meta['cpu']}, gpu {meta['gpu']}, {meta['time']}", "",
             "| shape | silos x columns x rows | backend | device | precision | silos run | G site-updates/s | ns/site |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        dims = f"{r['silos']} x {r['columns']} x {r['rows']}"
        if r.get("error"):
            lines.append(f"| {r['shape']} | {dims} | {r['backend']} | {r['device']} | {r['precision']} | – | "
                         f"error: {r['error'][:60]} | – |")
        else:
            lines.append(f"| {r['shape']} | {dims} | {r['backend']} | {r['device']} | {r['precision']} | "
                         f"{r['silos_run']} | {r['site_updates_per_s'] / 1e9:.3f} | {r['ns_per_site']:.3f} |")
    return "\n".join(lines) + "\n"
