"""Kernel benchmark: site-updates/s and ns/site for every backend x device x precision.

grainstress kernels are timed through ``kernel.run_batch`` (what the runner
calls: launch, on-device histogram at the bottom depth, and the copy of the
per-granule summaries back to the host), after one warm-up batch that
compiles the kernels.  The best of ``--repeat`` runs is reported.  CPU
backends too slow for the full GPU shape run a proportionally smaller
number of silos, and rows when one silo is already too many (the column "silos run" counts
whole silos of the shape: site-updates run / (columns × rows)); rates are per site either way.
"""
from __future__ import annotations

import json
import platform
import time
from pathlib import Path

from .shapes import SHAPES, bench_scene, tensorial_scene, time_kernel

MAX_SLOW_SITES = 2e8  # cap on site-updates for numpy-speed runs (~10 s each)


def _devices(backend):
    if backend == "numpy":
        return ["cpu"]
    from grainstress.backends.select import cuda_present
    devs = ["cpu"]
    if cuda_present():
        devs.append("cuda")
    return devs


def _time_grainstress(backend, device, precision, shape, repeat, max_sites=None, model="q"):
    """(silos run, best seconds) of one benchmark row; ``model``: "q" (bench_scene) or "tensorial"."""
    args = (backend, device, precision, shape, repeat, MAX_SLOW_SITES if max_sites is None else max_sites, model)
    if backend == "taichi":
        # Taichi holds one architecture per process: every (device, precision) runs in a fresh child
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(1) as pool:
            # the cap travels as an argument: a spawned child re-imports this module with the default
            return pool.apply(_time_in_process, args)
    return _time_in_process(*args)


# Warp schemes timed side by side on CUDA (models/q/warp/kernel.py chooses one per width; these
# rows are the measurement behind that choice): "warp" is what auto picks, "warp[scheme]" is forced
WARP_SCHEMES = ("sweep", "reg", "rows", "tile")


def _backend_variants(backend, device, precision, cols, schemes=None):
    if backend == "taichi":
        return _taichi_variants(device, precision, cols)
    if backend != "warp" or device != "cuda":
        return [backend]
    from grainstress.models.q.warp.kernel import QKernel
    from grainstress.models.q.warp.register import fits
    from grainstress.models.q.warp.tile import geometry

    strip = QKernel.tile_strip(precision)
    can = {"sweep": cols <= QKernel.sweep_max_width, "reg": fits(precision, cols, False), "rows": True,
           "tile": geometry(precision, cols, 2, False, strip) is not None}
    # and what the cheaper generator buys (run.rng = "philox4x32-7", the scheme auto picks)
    # and (fixed q, no draw at all) what the RNG costs
    wanted = schemes.split(",") if schemes else list(WARP_SCHEMES) + ["philox4x32-7", "fixed"]
    return [backend] + [f"warp[{s}]" for s in WARP_SCHEMES if can[s] and s in wanted] + \
        [f"warp[auto,{v}]" for v in ("philox4x32-7", "fixed") if v in wanted]


def _taichi_variants(device, precision, cols):
    """"taichi" (the design auto picks: the sweep on these shapes) and "taichi[reg]" (the row in
    registers, models/q/taichi/register.py) where it applies to the benchmark scene."""
    from grainstress.models.q.taichi import register
    from grainstress.models.q.taichi.spec import spec_of
    from grainstress.models.registry import plan_from_scene

    from .shapes import bench_scene

    plan = plan_from_scene(bench_scene(1, cols, 2, precision, "taichi", device))
    return ["taichi", "taichi[reg]"] if register.usable(plan, spec_of(plan)) else ["taichi"]


def warp_variant(backend):
    """``(backend, rng, family)`` of a row's backend name, the scheme set: "warp[scheme,rng]" sets
    GRAINSTRESS_WARP_SCHEME = scheme (unless "auto") and runs "warp" with that generator ("fixed":
    the q-model without any random number); "taichi[design]" sets GRAINSTRESS_TAICHI_DESIGN and
    runs "taichi"; any other name runs as it is, with the scheme auto."""
    import os

    rng, family = "philox4x32-10", "uniform"
    os.environ.pop("GRAINSTRESS_WARP_SCHEME", None)
    os.environ.pop("GRAINSTRESS_TAICHI_DESIGN", None)
    if backend.startswith("taichi["):
        os.environ["GRAINSTRESS_TAICHI_DESIGN"] = backend[7:-1]
        return "taichi", rng, family
    if backend.startswith("warp["):
        scheme, _, rng = backend[5:-1].partition(",")
        rng = rng or "philox4x32-10"
        if rng == "fixed":   # the same kernel without any random number: what the RNG costs
            rng, family = "philox4x32-10", "fixed"
        if scheme != "auto":
            os.environ["GRAINSTRESS_WARP_SCHEME"] = scheme
        backend = "warp"
    return backend, rng, family


def _time_in_process(backend, device, precision, shape, repeat, max_sites, model="q"):
    backend, rng, family = warp_variant(backend)
    silos, cols, rows = shape
    full_rows = rows
    if device == "cpu":
        silos, rows = slow_size(silos, cols, rows, max_sites * (4 if backend != "numpy" else 1))
    if model == "tensorial":
        scene = tensorial_scene(silos, cols, rows, precision, backend, device)
    else:
        scene = bench_scene(silos, cols, rows, precision, backend, device, q=family, rng=rng)
    best, _ = time_kernel(scene, silos, repeat)
    return silos * rows / full_rows, best


def slow_size(silos, cols, rows, max_sites):
    """(silos, rows) of a NumPy-speed run: fewer silos first, then fewer rows, so that at most
    ``max_sites`` site-updates run (a CPU backend's rate per site does not depend on either)."""
    silos = max(1, min(silos, int(max_sites // (cols * rows))))
    if silos * cols * rows > max_sites:
        rows = max(2, int(max_sites // (silos * cols)))
    return silos, rows


def _time_peer(name, precision, shape, repeat, on_gpu):
    from . import peers

    silos, cols, rows = shape
    if name == "numpy-plain":
        silos, rows_run = slow_size(silos, cols, rows, MAX_SLOW_SITES)
        return silos * rows_run / rows, peers.numpy_plain(silos, cols, rows_run, precision)
    if not on_gpu:
        return None
    fn = {"jax-scan": peers.jax_scan, "cupy": peers.cupy_loop}[name]
    return silos, fn(silos, cols, rows, precision, repeat)


def run_kernels(args):
    from grainstress.backends.select import cuda_present
    from grainstress.models.registry import MODELS

    size = args.size or ("gpu" if cuda_present() else "cpu")
    wanted = args.backends.split(",")
    rows_out = []
    global MAX_SLOW_SITES
    MAX_SLOW_SITES = args.max_slow_sites
    shapes = SHAPES[size]
    if args.shapes:
        unknown = set(args.shapes.split(",")) - set(shapes)
        if unknown:
            raise SystemExit(f"--shapes: unknown {sorted(unknown)}; size {size!r} has {sorted(shapes)}")
        shapes = {k: v for k, v in shapes.items() if k in args.shapes.split(",")}
    models = args.models.split(",")

    def devices(backend):
        return [d for d in _devices(backend) if backend == "numpy" or d in args.devices.split(",")]

    for shape_name, shape in (shapes.items() if "q" in models else ()):
        for precision in ("float32", "float64"):
            for backend in [b for b in ("numpy", "warp", "taichi") if b in wanted and b in MODELS["q"].backends()]:
                for device in devices(backend):
                    for variant in _backend_variants(backend, device, precision, shape[1], args.schemes):
                        try:
                            silos, sec = _time_grainstress(variant, device, precision, shape, args.repeat)
                        except Exception as err:  # a backend/device that cannot run here is reported, not fatal
                            rows_out.append(_row(shape_name, shape, variant, device, precision, None, None, str(err)))
                            continue
                        rows_out.append(_row(shape_name, shape, variant, device, precision, silos, sec))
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
    if "tensorial" in models:
        from .tensorial import tensorial_rows   # the tensorial models' rows (model = "tensorial")
        rows_out += tensorial_rows(shapes, wanted, args.repeat, MAX_SLOW_SITES, devices, _row, _fmt)
    if "q3d" in models:
        from .layers import layer_rows          # the 2+1-D q-model's rows (model = "q3d", its own shapes)
        rows_out += layer_rows(size, wanted, args.repeat, MAX_SLOW_SITES, devices, _row, _fmt, cuda_present())
    if "tensorial3d" in models:
        from .tensorial3d import tensorial3d_rows   # the 2+1-D tensorial rows (model = "tensorial3d")
        rows_out += tensorial3d_rows(size, wanted, args.repeat, MAX_SLOW_SITES, devices, _row, _fmt)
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
            f"{r['site_updates_per_s'] / 1e9:9.3f} G/s  {r['ns_per_site']:9.3f} ns/site  (silos run {r['silos_run']:g})")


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
        if r.get("model") in ("tensorial", "q3d", "tensorial3d"):
            r = {**r, "backend": f"{r['backend']} ({r['model']})"}
        if r.get("error"):
            lines.append(f"| {r['shape']} | {dims} | {r['backend']} | {r['device']} | {r['precision']} | – | "
                         f"error: {r['error'][:60]} | – |")
        else:
            lines.append(f"| {r['shape']} | {dims} | {r['backend']} | {r['device']} | {r['precision']} | "
                         f"{r['silos_run']:.4g} | {r['site_updates_per_s'] / 1e9:.3f} | {r['ns_per_site']:.3f} |")
    return "\n".join(lines) + "\n"
