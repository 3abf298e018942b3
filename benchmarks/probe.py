"""Where the GPU time of the Warp kernels goes: ``python -m benchmarks.probe --out DIR`` (CUDA only).

Each case times ``run_batch`` of the benchmark scene (benchmarks/shapes.py) at two heights H1 < H2
and reports the rate of the *marginal* rows, (H2 - H1)·silos·columns / (t(H2) - t(H1)), which
leaves out every cost paid once per batch (row 0, the reductions, the copies to the host), beside
the plain rate at H2.  The cases vary one thing at a time: the scheme (``reg1``: REG with one row
body for both parities; ``tile32``: TILE with float32 strips of 32 columns), the Philox rounds (or no draw at all: fixed q), threads per block, the
width (the size of the unrolled row), the precision, the model.  Differences between cases
place the time: RNG = t(philox) - t(fixed), launch and batch overhead = plain - marginal.

Writes probe.json and probe.md in DIR.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from .shapes import bench_scene, tensorial_scene, time_kernel

# name, model, silos, columns, precision, scheme, rng, q family, threads per block
CASES = [
    ("reg f32", "q", 262144, 32, "float32", "reg", "philox4x32-10", "uniform", 256),
    ("reg f32 block 128", "q", 262144, 32, "float32", "reg", "philox4x32-10", "uniform", 128),
    ("reg f32 block 64", "q", 262144, 32, "float32", "reg", "philox4x32-10", "uniform", 64),
    ("reg f32 philox-7", "q", 262144, 32, "float32", "reg", "philox4x32-7", "uniform", 256),
    ("reg f32 fixed q", "q", 262144, 32, "float32", "reg", "philox4x32-10", "fixed", 256),
    ("reg1 f32", "q", 262144, 32, "float32", "reg1", "philox4x32-10", "uniform", 256),
    ("reg1 f32 block 128", "q", 262144, 32, "float32", "reg1", "philox4x32-10", "uniform", 128),
    ("reg1 f32 fixed q", "q", 262144, 32, "float32", "reg1", "philox4x32-10", "fixed", 256),
    ("reg f32 W16", "q", 524288, 16, "float32", "reg", "philox4x32-10", "uniform", 256),
    ("reg1 f64", "q", 262144, 32, "float64", "reg1", "philox4x32-10", "uniform", 256),
    ("reg1 f32 W64", "q", 131072, 64, "float32", "reg1", "philox4x32-10", "uniform", 256),
    ("reg f64", "q", 262144, 32, "float64", "reg", "philox4x32-10", "uniform", 256),
    ("reg f64 fixed q", "q", 262144, 32, "float64", "reg", "philox4x32-10", "fixed", 256),
    ("reg f32 W64", "q", 131072, 64, "float32", "reg", "philox4x32-10", "uniform", 256),
    ("reg f32 W64 block 128", "q", 131072, 64, "float32", "reg", "philox4x32-10", "uniform", 128),
    ("tile f32 W1024", "q", 4096, 1024, "float32", "tile", "philox4x32-10", "uniform", 256),
    ("tile f32 W1024 strip 32", "q", 4096, 1024, "float32", "tile32", "philox4x32-10", "uniform", 256),
    ("tile f64 W1024", "q", 4096, 1024, "float64", "tile", "philox4x32-10", "uniform", 256),
    ("tensorial reg f32", "t", 262144, 32, "float32", "reg", "", "", 256),
    ("tensorial reg f32 block 128", "t", 262144, 32, "float32", "reg", "", "", 128),
    ("tensorial reg f64", "t", 262144, 16, "float64", "reg", "", "", 256),
    # the tensorial register bound (tensorial_register.MAX_REGISTERS): 128 words of row state against sweep
    ("tensorial reg f64 W32", "t", 262144, 32, "float64", "reg", "", "", 256),
    ("tensorial sweep f64 W32", "t", 262144, 32, "float64", "sweep", "", "", 256),
    ("tensorial reg f32 W64", "t", 131072, 64, "float32", "reg", "", "", 256),
    ("tensorial sweep f32 W64", "t", 131072, 64, "float32", "sweep", "", "", 256),
    ("tensorial reg f32 W128", "t", 65536, 128, "float32", "reg", "", "", 256),
    ("tensorial sweep f32 W128", "t", 65536, 128, "float32", "sweep", "", "", 256),
]


def _time(model, silos, cols, rows, prec, scheme, rng, q, block, repeat, device):
    from grainstress.kernels.warp.host import WarpHost
    from grainstress.kernels.warp.qmodel import QKernel

    QKernel.reg_one_body = scheme == "reg1"      # "reg1": REG with one row body for both parities
    # "tile": TILE with float32 strips of 64 columns (the default before the fourth session), "tile32": of 32
    QKernel.tile_strip_max_columns = 32 if scheme == "tile32" else 64
    scheme = {"reg1": "reg", "tile32": "tile"}.get(scheme, scheme)
    os.environ["GRAINSTRESS_WARP_SCHEME"] = scheme
    WarpHost.sweep_block_dim = block
    if model == "q":
        sc = bench_scene(silos, cols, rows, prec, "warp", device, q=q, rng=rng)
    else:
        sc = tensorial_scene(silos, cols, rows, prec, "warp", device)
    best, kernel = time_kernel(sc, silos, repeat)
    assert kernel.spec.scheme == scheme, (kernel.spec.scheme, scheme)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.probe")
    ap.add_argument("--out", required=True)
    ap.add_argument("--rows", default="512,1536", help="the two heights H1,H2")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", default=None, help="comma-separated case names (default: all)")
    ap.add_argument("--device", default="cuda", help="cuda, or cpu with --shrink to check the script")
    ap.add_argument("--shrink", type=int, default=1, help="divide every case's silos by this")
    a = ap.parse_args(argv)
    h1, h2 = (int(x) for x in a.rows.split(","))
    pick = None if a.cases is None else set(a.cases.split(","))
    import warp as wp

    wp.config.quiet = True
    wp.init()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    dev = wp.get_device(a.device).name
    rows = []
    for name, model, silos, cols, prec, scheme, rng, q, block in CASES:
        if pick is not None and name not in pick:
            continue
        silos = max(1, silos // a.shrink)
        t1 = _time(model, silos, cols, h1, prec, scheme, rng, q, block, a.repeat, a.device)
        t2 = _time(model, silos, cols, h2, prec, scheme, rng, q, block, a.repeat, a.device)
        sites2 = silos * cols * h2
        marginal = silos * cols * (h2 - h1) / max(t2 - t1, 1e-12)
        row = dict(case=name, model=model, silos=silos, columns=cols, precision=prec, scheme=scheme, rng=rng,
                   q=q, block=block, rows=[h1, h2], seconds=[t1, t2], plain_Gs=sites2 / t2 / 1e9,
                   marginal_Gs=marginal / 1e9)
        rows.append(row)
        print(f"{name:32s} plain {row['plain_Gs']:8.1f} G/s  marginal {row['marginal_Gs']:8.1f} G/s  "
              f"t = {t1 * 1e3:.2f} / {t2 * 1e3:.2f} ms", flush=True)
        _write(out, dev, rows, h1, h2)     # after every case: a time-limited run keeps what it measured


def _write(out, dev, rows, h1, h2):
    (out / "probe.json").write_text(json.dumps({"device": dev, "rows": rows}, indent=1))
    lines = [f"# Kernel probe on {dev}", "", f"`python -m benchmarks.probe --rows {h1},{h2}`: plain = the rate "
             f"of run_batch at H = {h2}; marginal = rows {h1}+1..{h2} only (no per-batch cost)", "",
             "| case | silos x columns | precision | scheme | block | plain G/s | marginal G/s |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['silos']} x {r['columns']} | {r['precision']} | {r['scheme']} | "
                     f"{r['block']} | {r['plain_Gs']:.1f} | {r['marginal_Gs']:.1f} |")
    (out / "probe.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
