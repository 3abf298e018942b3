"""``python -m benchmarks kernels|accuracy|runner|effects|endtoend ...`` (``--help`` for each)."""
from __future__ import annotations

import argparse
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks")
    sub = ap.add_subparsers(dest="what", required=True)
    k = sub.add_parser("kernels", help="site-updates/s of every backend x device x precision, with peers")
    k.add_argument("--size", choices=["ci", "cpu", "gpu"], default=None,
                   help="problem sizes (default: gpu when CUDA is present, else cpu)")
    k.add_argument("--out", default="benchmarks/results", help="folder for kernels.json and kernels.md")
    k.add_argument("--backends", default="numpy,warp,taichi,peers", help="comma-separated subset")
    k.add_argument("--repeat", type=int, default=3, help="timed repetitions (the best is reported)")
    k.add_argument("--shapes", default=None, help="comma-separated subset of the size's shapes")
    k.add_argument("--devices", default="cpu,cuda", help="devices of the warp/taichi backends (numpy: cpu)")
    k.add_argument("--models", default="q,tensorial,q3d,tensorial3d",
                   help="q, tensorial, q3d (2+1-D q-model) and/or tensorial3d (2+1-D three-leg model) rows")
    k.add_argument("--schemes", default=None,
                   help="Warp scheme variants timed beside auto on CUDA (default: every one that applies)")
    k.add_argument("--max-slow-sites", type=float, default=2e8,
                   help="cap on the site-updates of a NumPy-speed run (the rate is per site either way)")
    a = sub.add_parser("accuracy", help="error against wall time for each knob, with the Pareto frontier")
    a.add_argument("--size", choices=["ci", "cpu", "gpu"], default=None)
    a.add_argument("--out", default="benchmarks/results")
    a.add_argument("--backend", default="auto")
    a.add_argument("--studies", default=None, help="comma-separated subset of the studies")
    a.add_argument("--replot", default=None, metavar="JSON",
                   help="redraw the figure of a stored accuracy.json instead of running the studies")
    a.add_argument("--png", default=None, help="with --replot: the figure's path (default: beside the JSON)")
    a.add_argument("--label", default=None, help="with --replot: the machine, shown in the title (e.g. H100)")
    r = sub.add_parser("runner", help="runner overhead per batch and Dask worker scaling")
    r.add_argument("--columns", type=int, default=64)
    r.add_argument("--rows", type=int, default=256)
    r.add_argument("--realisations", type=int, default=4096)
    r.add_argument("--batch", type=int, default=256)
    r.add_argument("--backend", default="numpy")
    r.add_argument("--precision", default="float64")
    r.add_argument("--workers", default="1,2")
    r.add_argument("--gpu", action="store_true")
    r.add_argument("--out", default="benchmarks/results")
    m = sub.add_parser("premerge", help="per-batch fixed cost with and without the device-side pre-merge (Warp)")
    m.add_argument("--columns", type=int, default=32)
    m.add_argument("--rows", type=int, default=64)
    m.add_argument("--realisations", type=int, default=16384)
    m.add_argument("--batch", type=int, default=1024)
    m.add_argument("--precision", default="float32")
    m.add_argument("--profile", action="store_true", help="observe the profile too (a summary of every row)")
    m.add_argument("--repeat", type=int, default=3)
    m.add_argument("--gpu", action="store_true")
    m.add_argument("--out", default="benchmarks/results")
    e = sub.add_parser("effects", help="what each effect costs: the kernel scene with one effect added at a time")
    e.add_argument("--silos", type=int, default=4096)
    e.add_argument("--columns", type=int, default=32)
    e.add_argument("--rows", type=int, default=256)
    e.add_argument("--precision", default="float32")
    e.add_argument("--backend", default="auto")
    e.add_argument("--device", default=None)
    e.add_argument("--repeat", type=int, default=3)
    e.add_argument("--out", default="benchmarks/results")
    d = sub.add_parser("endtoend", help="grainstress run (the CLI) against the bare kernel rate of the same shapes")
    d.add_argument("--gpu", action="store_true", help="on CUDA (default size gpu); else the CPU (size cpu)")
    d.add_argument("--size", choices=["ci", "cpu", "gpu"], default=None)
    d.add_argument("--scenes", default=None, help="comma-separated subset of: ensemble, observers")
    d.add_argument("--backend", default="auto")
    d.add_argument("--precision", default="float32")
    d.add_argument("--repeat", type=int, default=3, help="timed kernel batches (the best is reported)")
    d.add_argument("--repeat-cli", type=int, default=None,
                   help="timed CLI runs, the best reported (default 2 with --gpu, where the first full-size run "
                        "of the every-observer scene took 10.9 s against 4.5 without the figure, whose own cost is "
                        "0.8 s: a first-run cost; else 1)")
    d.add_argument("--cold", action=argparse.BooleanOptionalAction, default=None,
                   help="also time the CLI in a new process (default: on with --gpu)")
    d.add_argument("--out", default="benchmarks/results")
    n = sub.add_parser("no-tension", help="what the no-tension rules cost (three-leg model, p_M = 1)")
    n.add_argument("--silos", type=int, default=256)
    n.add_argument("--numpy-silos", type=int, default=16)
    n.add_argument("--columns", type=int, default=256)
    n.add_argument("--rows", type=int, default=256)
    n.add_argument("--precision", default="float64")
    n.add_argument("--backends", default="numpy,warp,taichi")
    n.add_argument("--response", action="store_true", help="also the (tangent) point response")
    n.add_argument("--repeat", type=int, default=3)
    n.add_argument("--out", default="benchmarks/results")
    args = ap.parse_args(argv)
    if args.what == "kernels":
        from .kernels import run_kernels
        run_kernels(args)
    elif args.what == "premerge":
        from .premerge import run_premerge
        run_premerge(args)
    elif args.what == "runner":
        from .runner import run_runner
        run_runner(args)
    elif args.what == "endtoend":
        from .endtoend import run_endtoend
        run_endtoend(args)
    elif args.what == "no-tension":
        from .no_tension import run_no_tension
        run_no_tension(args)
    elif args.what == "effects":
        from .effects import run_effects
        run_effects(args)
    elif args.what == "accuracy" and args.replot:
        from .accuracy_plot import replot
        print(replot(args.replot, args.png, args.label))
    elif args.what == "accuracy":
        from .accuracy import run_accuracy
        run_accuracy(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
