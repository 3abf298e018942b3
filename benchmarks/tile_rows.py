"""The TILE scheme's rows per launch (issue 19, wide silos): ``python -m benchmarks.tile_rows``.

A TILE launch emits T rows of a strip of S columns from a register window of V = hL + S + hR columns
(:mod:`grainstress.models.q.warp.tile`).  The halos hL, hR are the light cone of the T rows, rounded up to
whole Philox blocks, and every launch computes them again: at S = 32 float32 columns and N = 2, T = 15 has
halos of 8 + 8 (each row computes 48 columns for 32 it keeps), T = 7 and T = 3 halos of 4 + 4 (40 for 32),
for 15/7 = 2.1 or 5 times the launches and window loads.  The bits do not depend on T (the same per-strip
sums in the same order: ``tests/models/q/test_warp_equivalence.py``), so T is a pure speed choice, timed
here on the kernel benchmark's shapes (``benchmarks.shapes``: q-model N = 2, uniform q, histogram at the
bottom; periodic), all T values in one process (T is part of the kernel's spec, so each has its own kernels).

    python -m benchmarks.tile_rows --device cuda --shapes medium,wide --rows 15,7,3 --out DIR   # DIR/tile_rows.md
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from .shapes import SHAPES, bench_scene, time_kernel


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.tile_rows", description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--size", default=None, help="a size of benchmarks/shapes.py (default: gpu on cuda, ci on cpu)")
    ap.add_argument("--shapes", default="medium,wide")
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--rows", default="15,7,3", help="comma-separated T values (odd)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2, help="the T values are timed in turn this many times")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    from grainstress.models.q.warp import tile
    from grainstress.models.q.warp.kernel import QKernel

    size = a.size or ("gpu" if a.device == "cuda" else "ci")
    rows = []
    for shape in a.shapes.split(","):
        if shape not in SHAPES[size]:
            continue
        R, W, H = SHAPES[size][shape]
        sc = bench_scene(R, W, H, a.precision, "warp", a.device)
        best = {}
        for _ in range(a.rounds):          # interleaved, so that a clock drift shows up as spread, not as a T effect
            for T in (int(v) for v in a.rows.split(",")):
                QKernel.tile_rows_per_launch = T
                t, k = time_kernel(sc, R, a.repeat)
                if k.spec.scheme != "tile":
                    raise SystemExit(f"{shape}: the kernel runs {k.spec.scheme}, not tile")
                g = tile.geometry_of(k.spec)
                best[T] = min(best.get(T, (t, g))[0], t), g
        QKernel.tile_rows_per_launch = 0
        for T, (t, g) in best.items():
            rows.append({"shape": shape, "shape_rwh": [R, W, H], "T": g.T, "S": g.S, "hL": g.hL, "hR": g.hR,
                         "seconds": t, "gs": R * W * H / t / 1e9})
            print(f"{shape:8s} T {g.T:2d} (S {g.S}, halos {g.hL}+{g.hR}): {t * 1e3:9.2f} ms  "
                  f"{rows[-1]['gs']:8.1f} G site-updates/s", flush=True)
    if a.out:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "tile_rows.json").write_text(json.dumps({"device": a.device, "precision": a.precision,
                                                          "rows": rows}, indent=1))
        md = [f"Warp TILE, {a.precision}, {a.device}: best of {a.repeat} x {a.rounds} rounds", "",
              "| shape | T | halos | ms | G site-updates/s |", "| --- | --- | --- | --- | --- |"]
        md += [f"| {r['shape']} {'x'.join(map(str, r['shape_rwh']))} | {r['T']} | {r['hL']}+{r['hR']} | "
               f"{r['seconds'] * 1e3:.2f} | {r['gs']:.1f} |" for r in rows]
        (a.out / "tile_rows.md").write_text("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
