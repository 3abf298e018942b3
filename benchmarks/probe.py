"""Where the GPU time of the Warp kernels goes: ``python -m benchmarks.probe --out DIR`` (CUDA only).

Each case times ``run_batch`` of the benchmark scene (benchmarks/shapes.py) at two heights H1 < H2
and reports the rate of the *marginal* rows, (H2 - H1)·silos·columns / (t(H2) - t(H1)), which
leaves out every cost paid once per batch (row 0, the reductions, the copies to the host), beside
the plain rate at H2.  The cases vary one thing at a time: the scheme (``reg1``: REG with one row
body for both parities; ``tile32``: TILE with float32 strips of 32 columns), the Philox rounds (or no draw at all: fixed q), threads per block, the
width (the size of the unrolled row), the precision, the model.  Differences between cases
place the time: RNG = t(philox) - t(fixed), launch and batch overhead = plain - marginal.

Writes probe.json and probe.md in DIR.

``--reductions``: instead, the per-row granule reductions and the download alone, at the effect table's
shape (262144 realisations, 1024 rows, 16 rows per chunk: the profile's chunks), on synthetic sums,
against the layout before (row index fastest, kernels copied here as they were), and the download of
the profile's two (granules, rows, 1) float64 outputs by ``numpy().copy()`` against the pinned path
(``WarpHost._to_host``).  Writes reductions.json in DIR.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from .shapes import bench_scene, tensorial_scene, time_kernel
from .timing import best_of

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
    from grainstress.backends.warp.host import WarpHost
    from grainstress.models.q.warp.kernel import QKernel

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


def _old_reductions():
    """The per-granule kernels of backends/warp/reduce.py before the layout change (launch dim (granules, rows)),
    kept here, frozen, as the baseline the new ones are timed against (twopass4 has no other copy now)."""
    import warp as wp

    from grainstress.backends.warp.reduce import F1, F3, F4, GRANULE

    def _total(X, t, a, b, square):
        v = wp.float64(0.0)
        for s in range(X.shape[3]):
            v = v + X[t, a, b, s]
        if square != 0:
            v = v * v
        return v

    def shifted_old(X, a1, a2, shift, t_off, sites, nb, mean, m2, col):
        gi, t = wp.tid()
        b0 = gi * GRANULE
        b1 = wp.min(nb, b0 + GRANULE)
        s1 = wp.float64(0.0)
        s2 = wp.float64(0.0)
        for b in range(b0, b1):
            for s in range(X.shape[3]):
                s1 = s1 + X[t, a1, b, s]
                s2 = s2 + X[t, a2, b, s]
        n = wp.float64((b1 - b0) * sites)
        mean[gi, t + t_off, col] = shift[t + t_off] + s1 / n
        m2[gi, t + t_off, col] = wp.max(s2 - s1 * s1 / n, wp.float64(0.0))

    def twopass4_old(X, a, square, t_off, nb, mean, m2, col):
        gi, t = wp.tid()
        b0 = gi * GRANULE
        b1 = wp.min(nb, b0 + GRANULE)
        tot = wp.float64(0.0)
        for b in range(b0, b1):
            tot = tot + _total(X, t, a, b, square)
        mu = tot / wp.float64(b1 - b0)
        ss = wp.float64(0.0)
        for b in range(b0, b1):
            d = _total(X, t, a, b, square) - mu
            ss = ss + d * d
        mean[gi, t + t_off, col] = mu
        m2[gi, t + t_off, col] = ss

    # this file has `from __future__ import annotations` (string annotations Warp would look up in the
    # module's globals): the argument types are set as objects instead
    shifted_old.__annotations__ = dict(X=F4, a1=int, a2=int, shift=F1, t_off=int, sites=int, nb=int, mean=F3, m2=F3,
                                       col=int)
    twopass4_old.__annotations__ = dict(X=F4, a=int, square=int, t_off=int, nb=int, mean=F3, m2=F3, col=int)
    _total.__annotations__ = dict(X=F4, t=int, a=int, b=int, square=int)
    name = "benchmarks_probe_old_reduce"
    wp.set_module_options({"fuse_fp": False, "enable_backward": False}, module=name)
    _total = wp.func(_total, module=name)
    return (wp.kernel(shifted_old, module=name, enable_backward=False),
            wp.kernel(twopass4_old, module=name, enable_backward=False))


def reductions(out: Path, device: str, silos: int, height: int = 1024, rc: int = 16, repeat: int = 3):
    """Time the per-batch reduction launches (height // rc chunks of rc rows) and the download, old and new."""
    import numpy as np
    import warp as wp

    from grainstress.backends.warp import reduce
    from grainstress.backends.warp.host import WarpHost
    from grainstress.observables.granules import n_granules

    shifted_old, twopass4_old = _old_reductions()
    dev = wp.get_device(device)
    G, chunks = n_granules(silos), height // rc
    X = wp.array(np.random.default_rng(1).random((rc, 2, silos, 1)), dtype=wp.float64, device=dev)
    shift = wp.zeros(height, dtype=wp.float64, device=dev)
    outs = [wp.zeros((G, height, 2), dtype=wp.float64, device=dev) for _ in range(4)]
    cases = {
        "profile: shifted, old layout": lambda c: wp.launch(shifted_old, dim=(G, rc), device=dev,
            inputs=[X, 0, 1, shift, c * rc, 32, silos, outs[0], outs[1], 0]),
        "profile: shifted, new layout": lambda c: wp.launch(reduce.shifted, dim=(rc, G), device=dev,
            inputs=[X, 0, 1, shift, c * rc, 32, silos, outs[0], outs[1], 0]),
        "centroid: 2 x twopass4, old layout": lambda c: [wp.launch(twopass4_old, dim=(G, rc), device=dev,
            inputs=[X, 0, sq, c * rc, silos, outs[2 * sq], outs[2 * sq + 1], 0]) for sq in (0, 1)],
        "centroid: twopass4x2, new layout": lambda c: wp.launch(reduce.twopass4x2, dim=(rc, G), device=dev,
            inputs=[X, 0, 0, 0, 1, c * rc, silos, outs[0], outs[1], 0, outs[2], outs[3], 0]),
    }
    def batch(run):
        for c in range(chunks):
            run(c)
        wp.synchronize_device(dev)

    res = {}
    for name, run in cases.items():
        run(0)
        wp.synchronize_device(dev)
        res[name] = best_of(lambda: batch(run), repeat) * 1e3
    prof = [wp.zeros((G, height, 1), dtype=wp.float64, device=dev) for _ in range(2)]
    types_ns = type("H", (), {"wp_device": dev})()   # what WarpHost._to_host reads of its kernel
    b = {}
    for name, fetch in {"download: numpy().copy()": lambda: [a.numpy().copy() for a in prof],
                        "download: pinned (WarpHost._to_host)":
                            lambda: WarpHost._to_host(types_ns, b, {i: a for i, a in enumerate(prof)})}.items():
        fetch()
        res[name] = best_of(fetch, repeat) * 1e3
    for name, ms in res.items():
        print(f"{name:40s} {ms:9.2f} ms per batch ({silos} x {height} rows, {chunks} chunks)", flush=True)
    (out / "reductions.json").write_text(json.dumps({"device": dev.name, "silos": silos, "rows": height,
                                                     "rows_per_chunk": rc, "ms": res}, indent=1))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.probe")
    ap.add_argument("--out", required=True)
    ap.add_argument("--rows", default="512,1536", help="the two heights H1,H2")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", default=None, help="comma-separated case names (default: all)")
    ap.add_argument("--device", default="cuda", help="cuda, or cpu with --shrink to check the script")
    ap.add_argument("--shrink", type=int, default=1, help="divide every case's silos by this")
    ap.add_argument("--reductions", action="store_true", help="time the granule reductions and the download only")
    a = ap.parse_args(argv)
    h1, h2 = (int(x) for x in a.rows.split(","))
    pick = None if a.cases is None else set(a.cases.split(","))
    import warp as wp

    wp.config.quiet = True
    wp.init()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.reductions:
        return reductions(out, a.device, max(32, 262144 // a.shrink), repeat=a.repeat)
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
