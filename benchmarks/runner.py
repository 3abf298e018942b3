"""Runner scaling and overhead: realisations/s against Dask workers, and the
runner's per-batch cost against a bare loop of ``kernel.run_batch``.

Scene: the kernel benchmark's narrow shape (N = 2, uniform q, histogram at
the bottom) in batches of ``--batch`` realisations.  "bare" calls
``make_kernel(scene).run_batch`` back to back (no merging, no file);
"runner" is ``grainstress.run`` (merge tree, HDF5 rewrite after every batch,
provenance); "workers=N" is ``grainstress.run(..., workers=N)`` on a
loopback LocalCluster (no file, so compare it with "runner, no file").  Overhead per batch = (runner - bare) / batches.

That average mixes one-time costs (the first batch of a run with a file also pays the first
``xarray.Dataset`` of the process, which imports ``dask.array``: about 0.4 s on a 2-core machine)
with the cost that every batch pays, so the runner rows also give, from the times between
``on_batch`` calls against the bare loop's median batch: the first batch's extra time, and the
median extra time of the later batches ("steady").  "file kB" is the size of the finished file and
the largest size it had between batches.
"""
from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

from .shapes import bench_scene


def _intervals(t0: float, marks: list) -> list:
    return [b - a for a, b in zip([t0] + marks[:-1], marks)]


def _per_batch(t0: float, marks: list, bare_batch: float) -> dict:
    """First batch's and later batches' (median) time beyond a bare kernel batch, in ms."""
    dt = _intervals(t0, marks)
    out = {"first_batch_extra_ms": 1e3 * (dt[0] - bare_batch)}
    if len(dt) > 1:
        out["steady_extra_ms_per_batch"] = 1e3 * (statistics.median(dt[1:]) - bare_batch)
    return out


def run_runner(args):
    import grainstress
    from grainstress.models.registry import make_kernel

    W, H, R, B = args.columns, args.rows, args.realisations, args.batch
    scene = bench_scene(R, W, H, args.precision, args.backend, "cpu" if not args.gpu else "cuda")
    scene = scene.replace(**{"ensemble.batch": B})
    rows = []
    kernel = make_kernel(scene)
    kernel.run_batch(0, B)                                   # compile / warm up
    t0 = time.perf_counter()
    marks = []
    for r0 in range(0, R, B):
        kernel.run_batch(r0, min(R, r0 + B))
        marks.append(time.perf_counter())
    bare = time.perf_counter() - t0
    bare_batch = statistics.median(_intervals(t0, marks))
    nb = -(-R // B)
    rows.append({"mode": "bare kernel loop", "workers": 0, "seconds": bare, "realisations_per_s": R / bare,
                 "bare_ms_per_batch": 1e3 * bare_batch})
    marks = []
    t0 = time.perf_counter()
    grainstress.run(scene, progress=False, on_batch=lambda res: marks.append(time.perf_counter()))
    merge_only = time.perf_counter() - t0
    rows.append({"mode": "runner, no file (merge tree only)", "workers": 0, "seconds": merge_only,
                 "realisations_per_s": R / merge_only, "overhead_ms_per_batch": 1e3 * (merge_only - bare) / nb,
                 **_per_batch(t0, marks, bare_batch)})
    with tempfile.TemporaryDirectory() as tmp:
        out, sizes = Path(tmp) / "r.h5", []

        def on_batch(res):
            marks.append(time.perf_counter())
            sizes.append(out.stat().st_size)      # a stat: microseconds, in the next batch's interval

        marks = []
        t0 = time.perf_counter()
        grainstress.run(scene, out, progress=False, on_batch=on_batch)
        runner = time.perf_counter() - t0
    rows.append({"mode": "runner (merge + HDF5 per batch)", "workers": 0, "seconds": runner,
                 "realisations_per_s": R / runner, "overhead_ms_per_batch": 1e3 * (runner - bare) / nb,
                 **_per_batch(t0, marks, bare_batch), "file_kB": sizes[-1] / 1e3, "file_kB_max": max(sizes) / 1e3})
    for n in [int(x) for x in args.workers.split(",")]:
        from grainstress.runners.distributed import make_client
        client = make_client(workers=n)
        try:
            grainstress.run(scene.replace(**{"ensemble.realisations": B * n}), client=client, progress=False)  # warm
            t0 = time.perf_counter()
            grainstress.run(scene, client=client, progress=False)
            sec = time.perf_counter() - t0
        finally:
            cluster = client.cluster
            client.close()
            cluster.close()
        rows.append({"mode": "Dask LocalCluster", "workers": n, "seconds": sec, "realisations_per_s": R / sec})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"columns": W, "rows": H, "realisations": R, "batch": B, "backend": args.backend,
            "precision": args.precision, "batches": nb}
    (out / "runner.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    lines = [f"# Runner scaling ({R} realisations x {W} columns x {H} rows, batches of {B}, "
             f"backend {args.backend}, {args.precision})", "",
             "| mode | workers | wall s | realisations/s | overhead ms/batch | first batch extra ms | "
             "steady extra ms/batch | file kB (largest) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]

    def cell(r, key, fmt=".1f"):
        return format(r[key], fmt) if key in r else ""

    for r in rows:
        size = f"{r['file_kB']:.1f} ({r['file_kB_max']:.1f})" if "file_kB" in r else ""
        lines.append(f"| {r['mode']} | {r['workers']} | {r['seconds']:.2f} | {r['realisations_per_s']:.1f} | "
                     f"{cell(r, 'overhead_ms_per_batch')} | {cell(r, 'first_batch_extra_ms')} | "
                     f"{cell(r, 'steady_extra_ms_per_batch', '.2f')} | {size} |")
    (out / "runner.md").write_text("\n".join(lines) + "\n")
    print((out / "runner.md").read_text())
