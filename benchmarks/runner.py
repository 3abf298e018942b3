"""Runner scaling and overhead: realisations/s against Dask workers, and the
runner's per-batch cost against a bare loop of ``kernel.run_batch``.

Scene: the kernel benchmark's narrow shape (N = 2, uniform q, histogram at
the bottom) in batches of ``--batch`` realisations.  "bare" calls
``make_kernel(scene).run_batch`` back to back (no merging, no file);
"runner" is ``grainstress.run`` (merge tree, HDF5 rewrite after every batch,
provenance); "workers=N" is ``grainstress.run(..., workers=N)`` on a
loopback LocalCluster (no file, so compare it with "runner, no file").  Overhead per batch = (runner - bare) / batches.
"""
from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from .shapes import bench_scene


def run_runner(args):
    import grainstress
    from grainstress.kernels.registry import make_kernel

    W, H, R, B = args.columns, args.rows, args.realisations, args.batch
    scene = bench_scene(R, W, H, args.precision, args.backend, "cpu" if not args.gpu else "cuda")
    scene = scene.replace(**{"ensemble.batch": B})
    rows = []
    kernel = make_kernel(scene)
    kernel.run_batch(0, B)                                   # compile / warm up
    t0 = time.perf_counter()
    for r0 in range(0, R, B):
        kernel.run_batch(r0, min(R, r0 + B))
    bare = time.perf_counter() - t0
    nb = -(-R // B)
    rows.append({"mode": "bare kernel loop", "workers": 0, "seconds": bare, "realisations_per_s": R / bare})
    t0 = time.perf_counter()
    grainstress.run(scene, progress=False)
    merge_only = time.perf_counter() - t0
    rows.append({"mode": "runner, no file (merge tree only)", "workers": 0, "seconds": merge_only,
                 "realisations_per_s": R / merge_only, "overhead_ms_per_batch": 1e3 * (merge_only - bare) / nb})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        grainstress.run(scene, Path(tmp) / "r.h5", progress=False)
        runner = time.perf_counter() - t0
    rows.append({"mode": "runner (merge + HDF5 per batch)", "workers": 0, "seconds": runner,
                 "realisations_per_s": R / runner, "overhead_ms_per_batch": 1e3 * (runner - bare) / nb})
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
             "| mode | workers | wall s | realisations/s | overhead ms/batch |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['mode']} | {r['workers']} | {r['seconds']:.2f} | {r['realisations_per_s']:.1f} | "
                     f"{r.get('overhead_ms_per_batch', ''):{'.1f' if 'overhead_ms_per_batch' in r else ''}} |")
    (out / "runner.md").write_text("\n".join(lines) + "\n")
    print((out / "runner.md").read_text())
