"""The GPU end to end (issue 19): a user's ``grainstress run`` against the bare kernel rate of the same shapes.

Two scenes, each timed three ways in one process (and one call of the device tool):

* ``ensemble``: the kernel benchmark's scene (:func:`benchmarks.shapes.bench_scene`: q-model, N = 2,
  uniform q, periodic, histogram of w/<w> at the bottom, 64 bins on [0, 8)) with 32 columns x 1024 rows
  and 4 x 10^6 realisations (``--size gpu``), ``ensemble.batch = "auto"``;
* ``observers``: 1024 x 1024 with every observer (histograms, profile, response with samples,
  correlation and pressure at four depths, fields, outflow; open sides, which outflow needs).

Rates are site-updates/s = realisations x columns x rows / wall time.

* **kernel**: the kernel benchmark of the shape (``python -m benchmarks kernels``' timing,
  :func:`benchmarks.shapes.time_kernel`: ``kernel.run_batch`` of one batch of the bench scene,
  histogram only, best of ``--repeat`` after a warm-up); the yardstick of the targets;
* **kernel, same scene**: ``run_batch`` of the scene itself in one batch of the size the runner
  picks (for ``observers``: what the observers cost in the kernel, apart from the runner);
* **cli**: ``grainstress run SCENE.toml -o OUT.h5 --overwrite -q`` called in this process (typer's
  app, after the kernel timings compiled the kernels): scene file, runner, batches, merge tree,
  the HDF5 file after every batch, the figure; best of ``--repeat``; **cli --no-figure**: the same without
  the figure (a fixed cost of a few tenths of a second, whatever the ensemble);
  a warm-up run of 32 realisations first pays the process's one-time imports and first figure;
* **api**: ``grainstress.run(scene, OUT.h5)`` (the same without the CLI's figure), then the figure alone
  (``grainstress.plot.save``, ``figure_s``);
* **cli, new process** (``--cold``, default on the GPU): ``python -m grainstress run ...`` as a
  subprocess, wall time with the interpreter start, the imports and the kernel caches' loads.

Targets (issue 19): cli / kernel >= 0.8 for ``ensemble`` and >= 0.5 for ``observers``.
``--size cpu`` (4096 x 32 x 1024 and 32 x 256 x 256) is small enough for a 2-core machine in a few minutes
(``backend = "auto"`` on the CPU: Taichi); ``--size ci`` smaller still.
Writes endtoend.json and endtoend.md to ``--out``.
"""
from __future__ import annotations

import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .shapes import bench_scene, time_kernel

# size -> scene name -> (realisations, columns, rows, realisations of the kernel benchmark's batch)
SIZES = {
    "gpu": {"ensemble": (4_000_000, 32, 1024, 262144), "observers": (32768, 1024, 1024, 4096)},
    "cpu": {"ensemble": (4096, 32, 1024, 4096), "observers": (32, 256, 256, 32)},
    "ci": {"ensemble": (1024, 32, 128, 256), "observers": (32, 128, 128, 32)},
}
TARGETS = {"ensemble": 0.8, "observers": 0.5}


def every_observer(scene, rows):
    """The scene with every observer of the q-model on (outflow needs open sides)."""
    depths = sorted({max(1, rows // 16), max(1, rows // 4), max(1, rows // 2), rows})
    return scene.replace(**{
        "silo.boundary": "open",
        "observe.depths": depths,
        "observe.histogram": {"bins": 64, "u_max": 8.0},
        "observe.profile": True,
        "observe.response": {"depths": depths, "samples": 3},
        "observe.correlation": {"max_lag": 16},
        "observe.pressure": True,
        "observe.outflow": True,
        "observe.fields": True,
    })


def _scenes(size, precision, backend, device):
    out = {}
    for name, (R, W, H, kb) in SIZES[size].items():
        sc = bench_scene(R, W, H, precision, backend, device).replace(
            **{"name": f"endtoend-{name}", "ensemble.batch": "auto"})
        if name == "observers":
            sc = every_observer(sc, H)
        out[name] = (sc, R, W, H, kb)
    return out


def _runner_batch(scene):
    """The batch size the runner picks for the scene (``ensemble.batch = "auto"``) and the kernel."""
    from grainstress.models.registry import make_kernel, plan_from_scene
    from grainstress.runners.batching import auto_batch

    plan = plan_from_scene(scene)
    kernel = make_kernel(scene, plan)
    return auto_batch(plan, kernel, scene.ensemble.realisations), kernel


def _cli(args_list):
    from grainstress.cli import app

    t0 = time.perf_counter()
    try:
        app(args_list, standalone_mode=False)
    except SystemExit as e:       # typer.Exit on failure
        if e.code:
            raise RuntimeError(f"grainstress {' '.join(args_list)}: exit {e.code}") from e
    return time.perf_counter() - t0


def run_endtoend(args):
    import grainstress

    size = args.size or ("gpu" if args.gpu else "cpu")
    device = "cuda" if args.gpu else "cpu"
    cold = args.cold if args.cold is not None else args.gpu
    repeat_cli = args.repeat_cli or (2 if args.gpu else 1)
    scenes = _scenes(size, args.precision, args.backend, device)
    if args.scenes:
        scenes = {k: v for k, v in scenes.items() if k in args.scenes.split(",")}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, (sc, R, W, H, kb) in scenes.items():
            sites = R * W * H
            row = {"scene": name, "realisations": R, "columns": W, "rows": H, "precision": args.precision,
                   "backend": args.backend, "device": device}
            # the kernel benchmark of the shape: bench scene, histogram only, one batch of kb
            t, k = time_kernel(bench_scene(kb, W, H, args.precision, args.backend, device), kb, args.repeat)
            row["kernel_gs"] = kb * W * H / t / 1e9
            row["kernel_batch"] = kb
            row["kernel_backend"] = f"{getattr(k, 'backend', '?')}/{getattr(getattr(k, 'spec', None), 'scheme', '-')}"
            # the scene's own kernel, one batch of the runner's size
            batch, kern = _runner_batch(sc)
            kern.run_batch(0, min(batch, 64))
            t0 = time.perf_counter()
            nb = min(batch, R)
            kern.run_batch(0, nb)
            row["kernel_same_scene_gs"] = nb * W * H / (time.perf_counter() - t0) / 1e9
            row["runner_batch"] = batch
            del k, kern          # their device buffers, before the CLI's kernel allocates its own
            import gc
            gc.collect()
            toml = Path(tmp) / f"{name}.toml"
            toml.write_text(sc.to_toml())
            h5 = Path(tmp) / f"{name}.h5"
            # a warm-up run of one granule pays the CLI's one-time costs of the process (the imports of
            # h5py, xarray, dask.array and matplotlib, the first figure), which a user's run pays too
            # (see cli_new_process) but which are not per-run costs
            row["cli_warmup_s"] = _cli(["run", str(toml), "-o", str(Path(tmp) / "warm.h5"), "--overwrite", "-q",
                                        "--set", "ensemble.realisations=32"])
            best = min(_cli(["run", str(toml), "-o", str(h5), "--overwrite", "-q"]) for _ in range(repeat_cli))
            row["cli_s"] = best
            row["cli_gs"] = sites / best / 1e9
            nofig = min(_cli(["run", str(toml), "-o", str(h5), "--overwrite", "-q", "--no-figure"])
                        for _ in range(repeat_cli))
            row["cli_no_figure_s"] = nofig
            row["cli_no_figure_gs"] = sites / nofig / 1e9
            row["ratio_cli_no_figure_kernel"] = row["cli_no_figure_gs"] / row["kernel_gs"]
            row["file_MB"] = h5.stat().st_size / 1e6
            t0 = time.perf_counter()
            res = grainstress.run(sc, Path(tmp) / f"{name}-api.h5", overwrite=True, progress=False)
            row["api_s"] = time.perf_counter() - t0
            row["api_gs"] = sites / row["api_s"] / 1e9
            row["summary"] = res.provenance.get("run_summary", "")
            from grainstress.plot import save as save_figure
            t0 = time.perf_counter()
            save_figure(res, Path(tmp) / f"{name}.png")
            row["figure_s"] = time.perf_counter() - t0
            if cold:
                t0 = time.perf_counter()
                p = subprocess.run([sys.executable, "-m", "grainstress", "run", str(toml), "-o", str(h5),
                                    "--overwrite", "-q"], capture_output=True, text=True)
                row["cli_new_process_s"] = time.perf_counter() - t0
                row["cli_new_process_gs"] = sites / row["cli_new_process_s"] / 1e9
                if p.returncode:
                    row["cli_new_process_error"] = (p.stderr or p.stdout)[-400:]
            row["ratio_cli_kernel"] = row["cli_gs"] / row["kernel_gs"]
            row["ratio_cli_same_scene"] = row["cli_gs"] / row["kernel_same_scene_gs"]
            row["target"] = TARGETS[name]
            row["met"] = row["ratio_cli_kernel"] >= TARGETS[name]
            rows.append(row)
            print(f"{name}: kernel {row['kernel_gs']:.3g} G/s ({row['kernel_backend']}), same scene "
                  f"{row['kernel_same_scene_gs']:.3g}, cli {row['cli_gs']:.3g} ({best:.2f} s), api {row['api_gs']:.3g}"
                  + (f", new process {row['cli_new_process_gs']:.3g}" if cold else "")
                  + f"; cli/kernel {row['ratio_cli_kernel']:.2f}, without the figure "
                  f"{row['ratio_cli_no_figure_kernel']:.2f} (target {TARGETS[name]})", flush=True)
    machine = f"{platform.node()} ({platform.processor() or platform.machine()})"
    if args.gpu:
        try:
            machine = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                                     text=True).stdout.strip() or machine
        except OSError:
            pass
    meta = {"size": size, "machine": machine, "argv": sys.argv, "precision": args.precision, "backend": args.backend}
    (out / "endtoend.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    md = [f"# End to end: `grainstress run` against the kernel ({size} size, {machine}, {args.precision}, "
          f"backend {args.backend})", "",
          "| scene | realisations x columns x rows | kernel G/s (batch, scheme) | kernel, same scene G/s (batch) | "
          "cli G/s (s) | cli --no-figure G/s (s) | api G/s (s) | figure s | new process G/s (s) | cli / kernel | "
          "cli --no-figure / kernel | target | cli / same scene |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        newp = (f"{r['cli_new_process_gs']:.3g} ({r['cli_new_process_s']:.1f})" if "cli_new_process_gs" in r
                else "–")
        md.append(f"| {r['scene']} | {r['realisations']} x {r['columns']} x {r['rows']} | {r['kernel_gs']:.3g} "
                  f"({r['kernel_batch']}, {r['kernel_backend']}) | {r['kernel_same_scene_gs']:.3g} ({r['runner_batch']}) | "
                  f"{r['cli_gs']:.3g} ({r['cli_s']:.2f}) | {r['cli_no_figure_gs']:.3g} ({r['cli_no_figure_s']:.2f}) | "
                  f"{r['api_gs']:.3g} ({r['api_s']:.2f}) | {r['figure_s']:.2f} | {newp} | **{r['ratio_cli_kernel']:.2f}** | "
                  f"**{r['ratio_cli_no_figure_kernel']:.2f}** | "
                  f"{r['target']} {'met' if r['met'] else 'not met'} | {r['ratio_cli_same_scene']:.2f} |")
    md += ["", *[f"* {r['scene']}: {r['summary']}" for r in rows]]
    (out / "endtoend.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
