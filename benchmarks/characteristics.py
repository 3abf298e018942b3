"""Force histograms of the characteristics network (section ``numerics``) for the tail exponent β.

    python -m benchmarks.characteristics OUT.npz [--backend warp --device cuda] [--realisations R] ...

Runs the random symmetric model on its characteristics network (Δ = 0.1 by
default) with restarts every t_D (``--restart-depth``, in a) and stores the
histogram of u = F_t/<F_t> per *granule* (32 realisations) for the last
restart cycle before each depth of ``--windows`` (generations), so that the
tail exponent and its error can be estimated from independent sub-ensembles
(:func:`analyse`).  Also times the run.  The fits are done by
``python -m benchmarks.characteristics --analyse OUT.npz``.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np


def scene(width, height, realisations, delta, restart_depth, depths, bins, u_max, backend, device, precision, seed):
    import grainstress
    return grainstress.Scene.from_dict({
        "name": "characteristics-tail",
        "silo": {"width": width, "height": height},
        "model": {"kind": "characteristics", "c0": 1.0, "delta": delta, "restart_depth": restart_depth},
        "ensemble": {"realisations": realisations, "seed": seed},
        "observe": {"depths": depths, "histogram": {"bins": bins, "u_max": u_max}, "profile": False},
        "run": {"backend": backend, "device": device, "precision": precision}})


def measure(args) -> dict:
    from grainstress.models.registry import make_kernel
    n_d = int(np.floor(2 * 1.0 * args.restart_depth + 0.5))
    windows = [int(w) for w in args.windows.split(",")]
    depths = sorted({d for w in windows for d in range(w - n_d + 1, w + 1)})
    s = scene(args.width, max(windows), args.realisations, args.delta, args.restart_depth, depths, args.bins,
              args.u_max, args.backend, args.device, args.precision, args.seed)
    k = make_kernel(s)
    t0 = time.perf_counter()
    counts = []
    for r0 in range(0, args.realisations, args.batch):
        b = k.run_batch(r0, min(args.realisations, r0 + args.batch))
        counts += [g["hist_counts"] for g in b.granules]
    wall = time.perf_counter() - t0
    return {"counts": np.stack(counts), "depths": np.asarray(depths), "windows": np.asarray(windows),
            "n_d": n_d, "wall_s": wall, "point_generations": args.realisations * args.width * max(windows),
            "meta": json.dumps(vars(args))}


def analyse(path: str, u_mins=(1.5, 2.0, 2.5, 3.0), groups: int = 16) -> list[dict]:
    """β per window and threshold: fit of the pooled histogram, error from ``groups`` independent sub-ensembles."""
    from grainstress.observables.tail import fit_tail_counts
    z = np.load(path)
    meta = json.loads(str(z["meta"]))
    counts, depths, n_d = z["counts"], z["depths"], int(z["n_d"])
    edges = np.linspace(0.0, meta["u_max"], meta["bins"] + 1)
    G = counts.shape[0]
    out = []
    for w in z["windows"]:
        sel = (depths > w - n_d) & (depths <= w)
        c = counts[:, sel].sum(axis=1)                         # (granules, bins + 2)
        tot = c.sum()
        row = {"generation": int(w), "depth_a": w / 2.0, "negative_fraction": float(c[:, 0].sum() / tot),
               "points": int(tot)}
        for u in u_mins:
            try:
                f = fit_tail_counts(c[:, 1:-1].sum(0), edges, u, over=int(c[:, -1].sum()))
            except ValueError:                                  # too few counts above u
                continue
            part = np.array_split(np.arange(G), groups)
            sub = []
            for idx in part:
                cs = c[idx].sum(0)
                try:
                    sub.append(fit_tail_counts(cs[1:-1], edges, u, over=int(cs[-1])).beta)
                except ValueError:
                    pass
            sub = np.asarray(sub)
            # the pooled fit's error: spread of the sub-ensemble fits / sqrt(groups)
            row[f"beta_{u}"] = (f.beta, float(sub.std(ddof=1) / np.sqrt(len(sub))), f.beta_err)
        out.append(row)
    return out


def timing(backend, device, width, height, realisations, precision="float64") -> float:
    """Point-generations per second of a full run (profile, histogram and response observed)."""
    import grainstress
    s = grainstress.Scene.from_dict({
        "silo": {"width": width, "height": height},
        "model": {"kind": "characteristics", "c0": 1.0, "delta": 0.1, "restart_depth": 10.0},
        "ensemble": {"realisations": realisations},
        "observe": {"depths": [height], "histogram": {"bins": 100, "u_max": 5.0}, "response": {"depths": [height]}},
        "run": {"backend": backend, "device": device, "precision": precision}})
    grainstress.run(s, **{"ensemble.realisations": 32, "silo.height": 21, "observe.depths": [21],
                          "observe.response.depths": [21]})                       # compile, warm up
    t0 = time.perf_counter()
    grainstress.run(s)
    return realisations * width * height / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--analyse", action="store_true")
    ap.add_argument("--time", action="store_true", help="time a full run instead (OUT is ignored)")
    ap.add_argument("--height", type=int, default=200, help="--time: generations")
    ap.add_argument("--backend", default="numpy")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--precision", default="float64")
    ap.add_argument("--width", type=int, default=1000)
    ap.add_argument("--realisations", type=int, default=64)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--delta", type=float, default=0.1)
    ap.add_argument("--restart-depth", type=float, default=10.0)
    ap.add_argument("--windows", default="200,600,2000")
    ap.add_argument("--bins", type=int, default=120)
    ap.add_argument("--u-max", type=float, default=6.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.analyse:
        for row in analyse(args.out):
            print(json.dumps(row))
        return
    if args.time:
        rate = timing(args.backend, args.device, args.width, args.height, args.realisations, args.precision)
        print(f"timing {args.backend}/{args.device} {args.precision} W={args.width} H={args.height} "
              f"R={args.realisations}: {rate:.3g} point-generations/s")
        return
    res = measure(args)
    np.savez_compressed(args.out, **res)
    print(f"{args.backend}/{args.device}: {res['point_generations']:.3g} point-generations in {res['wall_s']:.2f} s "
          f"= {res['point_generations'] / res['wall_s']:.3g} /s")


if __name__ == "__main__":
    main()
