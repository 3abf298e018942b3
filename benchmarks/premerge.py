"""The per-batch fixed cost with and without the device-side pre-merge (issue 19), Warp.

Scene: the kernel benchmark's q-model (N = 2, uniform q, histogram at the bottom), with the profile
(``--profile``: a summary of every row, the largest per-granule table) or without, in batches of
``--batch`` realisations.  Three configurations of the runner, each in a fresh process state
(``GRAINSTRESS_PREMERGE``, ``GRAINSTRESS_OVERLAP``):

* ``per-granule``: the kernel copies every granule's summaries to the host, the MergeTree merges them;
* ``pre-merged``: the kernel merges them on the device in the tree's order, only the nodes are copied;
* ``pre-merged + overlap``: and the next batch's kernel runs while this one is merged and written.

For each: the bare ``kernel.run_batch`` loop (ms per batch, and the bytes its summaries take on the
host), then ``grainstress.run`` without a file and with the HDF5 update after every batch.  The fixed
cost per batch is the runner's steady time per batch (the median interval between ``on_batch`` calls
after the first batch, over ``--repeat`` runs) less the bare per-granule loop's time per batch, so
that what the pre-merge saves inside ``run_batch`` (the copy of G summaries) counts for it.
"""
from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
from pathlib import Path

CONFIGS = (("per-granule", "0", "0"), ("pre-merged", "1", "0"), ("pre-merged + overlap", "1", "1"))


def _nbytes(res) -> int:
    import numpy as np

    def size(v):
        if hasattr(v, "m2"):
            return np.asarray(v.mean).nbytes + np.asarray(v.m2).nbytes + np.asarray(v.n).nbytes
        return np.asarray(v).nbytes

    if res.nodes is not None:
        return sum(size(v) for _, node in res.nodes for v in node.values())
    return sum(size(v) for v in res.granules.values())


def run_premerge(args):
    import grainstress
    from grainstress.backends.contract import Premerge
    from grainstress.models.registry import make_kernel

    from .shapes import bench_scene

    W, H, R, B = args.columns, args.rows, args.realisations, args.batch
    scene = bench_scene(R, W, H, args.precision, "warp", "cuda" if args.gpu else "cpu")
    scene = scene.replace(**{"ensemble.batch": B, "observe.profile": bool(args.profile)})
    nb = -(-R // B)
    kernel = make_kernel(scene)
    bare = {}
    for label, pm in (("per-granule", None), ("pre-merged", Premerge())):
        kernel.premerge = pm
        kernel.run_batch(0, B)                               # compile / warm up
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            for r0 in range(0, R, B):
                res = kernel.run_batch(r0, min(R, r0 + B))
            times.append(time.perf_counter() - t0)
        bare[label] = {"ms_per_batch": 1e3 * statistics.median(times) / nb, "summary_bytes": _nbytes(res)}
    rows = []
    for label, pm, ov in CONFIGS:
        os.environ["GRAINSTRESS_PREMERGE"], os.environ["GRAINSTRESS_OVERLAP"] = pm, ov
        grainstress.run(scene.replace(**{"ensemble.realisations": B}), progress=False)   # warm
        walls = {"no file": [], "HDF5 per batch": []}
        steady = {"no file": [], "HDF5 per batch": []}
        for _ in range(args.repeat):
            for mode in walls:
                marks = []
                with tempfile.TemporaryDirectory() as tmp:
                    out = Path(tmp) / "r.h5" if mode != "no file" else None
                    t0 = time.perf_counter()
                    grainstress.run(scene, out, progress=False, on_batch=lambda res: marks.append(time.perf_counter()))
                    walls[mode].append(time.perf_counter() - t0)
                steady[mode] += [b - a for a, b in zip(marks[:-1], marks[1:])]   # every batch after the first
        for mode, w in walls.items():
            sec = statistics.median(w)
            st = 1e3 * statistics.median(steady[mode])
            rows.append({"config": label, "mode": mode, "seconds": sec, "realisations_per_s": R / sec,
                         "ms_per_batch": 1e3 * sec / nb, "steady_ms_per_batch": st,
                         "fixed_ms_per_batch": st - bare["per-granule"]["ms_per_batch"]})
    os.environ.pop("GRAINSTRESS_PREMERGE")
    os.environ.pop("GRAINSTRESS_OVERLAP")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"columns": W, "rows": H, "realisations": R, "batch": B, "batches": nb, "precision": args.precision,
            "profile": bool(args.profile), "device": "cuda" if args.gpu else "cpu", "repeat": args.repeat}
    (out / "premerge.json").write_text(json.dumps({"meta": meta, "bare": bare, "rows": rows}, indent=1))
    lines = [f"# Per-batch fixed cost, Warp {meta['device']} ({R} realisations x {W} columns x {H} rows, "
             f"batches of {B}, {args.precision}, profile {'on' if args.profile else 'off'})", "",
             "| bare `run_batch` loop | ms/batch | summaries on the host per batch (kB) |", "| --- | --- | --- |"]
    for label, v in bare.items():
        lines.append(f"| {label} | {v['ms_per_batch']:.2f} | {v['summary_bytes'] / 1e3:.1f} |")
    lines += ["", "| runner | mode | wall s | realisations/s | ms/batch (wall / batches) | steady ms/batch "
              "(median after the first) | fixed ms/batch (steady - bare per-granule) |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['config']} | {r['mode']} | {r['seconds']:.3f} | {r['realisations_per_s']:.4g} | "
                     f"{r['ms_per_batch']:.2f} | {r['steady_ms_per_batch']:.2f} | {r['fixed_ms_per_batch']:.2f} |")
    (out / "premerge.md").write_text("\n".join(lines) + "\n")
    print((out / "premerge.md").read_text())
