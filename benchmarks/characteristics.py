"""Force histograms of the characteristics network (section ``numerics``) for the tail exponent β.

    python -m benchmarks.characteristics OUT.npz [--backend warp --device cuda] [--realisations R] ...

Runs the random symmetric model on its characteristics network (Δ = 0.1 by
default) with restarts every t_D (``--restart-depth``, in a) and stores the
histogram of u = F_t/<F_t> per *granule* (32 realisations) for the last
restart cycle before each depth of ``--windows`` (generations), so that the
tail exponent and its error can be estimated from independent sub-ensembles
(:func:`analyse`).  Also times the run.  The fits are done by
``python -m benchmarks.characteristics --analyse OUT.npz``.

The restart readings' stationarity table (issue 17, section ``numerics``)::

    python -m benchmarks.characteristics OUT.jsonl --table [--size ci|cpu|gpu] [--readings cic,cic/reset,...]
                                                   # appends; runs already in OUT are skipped (resume)
    python -m benchmarks.characteristics OUT.jsonl --markdown      # the tables of benchmarks/RESULTS.md
    python -m benchmarks.characteristics OUT.jsonl --plot PNG      # var(u) against depth, every run

runs every reading (``rule[/shear[/at]]``: the scene keys ``model.restart``, ``restart_shear``,
``restart_at``) over t_D in {1, 2, 5, 10, 20, 50} a and Δ in {0.05, 0.1, 0.2} (c0 = 1, a periodic silo
of ``--width`` columns, depth T = ``--depth`` a), one JSON line per run: var(u) of the restart cycles
ending at T/4, T/2 and T with the drift exponent α between the last two, the negative fraction and β
(ML on u >= 1.5 and u >= 2) of the deepest cycle, every error a jackknife over groups of granules of 32
realisations (:mod:`grainstress.observables.stationarity`).  ``--size``: ``ci`` (64 × 200a, 64
realisations: a smoke run), ``cpu`` (64 × 800a, 256; NumPy, ~15 s a run on 2 cores), ``gpu`` (1024 ×
10⁴a, 2048; Warp on CUDA, for the GPU machine).  ``--table-width``, ``--depth``, ``--table-realisations``
override the size's.  A run whose forces overflow is recorded with NaN statistics ("diverges").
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


READINGS = ("cic", "cic/reset", "cic_staggered", "cic_staggered/reset", "nearest", "nearest_conservative",
            "cic/average/depth")
TABLE_TD = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
TABLE_DELTA = (0.05, 0.1, 0.2)
TABLE_SIZES = {"ci": {"width": 64, "depth": 200.0, "realisations": 64, "batch": 64, "backend": "numpy",
                      "device": "cpu"},
               "cpu": {"width": 64, "depth": 800.0, "realisations": 256, "batch": 256, "backend": "numpy",
                       "device": "cpu"},
               "gpu": {"width": 1024, "depth": 10000.0, "realisations": 2048, "batch": 2048, "backend": "warp",
                       "device": "cuda"}}
U_MINS = (1.5, 2.0)


def reading_keys(reading: str) -> dict:
    """``"cic_staggered/reset"`` -> the scene keys {"model.restart": ..., "model.restart_shear": ..., ...}."""
    keys = ("model.restart", "model.restart_shear", "model.restart_at")
    return dict(zip(keys, reading.split("/")))


def table_scene(reading, delta, t_d, width, depth, realisations, backend="numpy", device="cpu",
                precision="float64", seed=0, bins=120, u_max=6.0, pool_from=None):
    """(scene, n_D, windows): c0 = 1, H = 2·depth generations, histograms over the restart cycles ending
    at H/4, H/2 and H (each rounded down to a restart), and with ``pool_from`` (a) over every generation
    from that depth down to H."""
    import grainstress
    H = int(round(2.0 * depth))
    n_d = int(np.floor(2.0 * t_d + 0.5))
    windows = [max(n_d, n_d * ((H * k // 4) // n_d)) for k in (1, 2, 4)]
    depths = sorted({d for w in windows for d in range(w - n_d + 1, w + 1)}
                    | (set(range(int(round(2.0 * pool_from)) + 1, H + 1)) if pool_from else set()))
    s = grainstress.Scene.from_dict({
        "name": "characteristics-restart",
        "silo": {"width": width, "height": H},
        "model": {"kind": "characteristics", "c0": 1.0, "delta": delta, "restart_depth": t_d,
                  **{k.split(".")[1]: v for k, v in reading_keys(reading).items()}},
        "ensemble": {"realisations": realisations, "seed": seed},
        "observe": {"depths": depths, "histogram": {"bins": bins, "u_max": u_max}, "profile": True},
        "run": {"backend": backend, "device": device, "precision": precision}})
    return s, n_d, windows


def table_run(reading, delta, t_d, width, depth, realisations, backend="numpy", device="cpu",
              precision="float64", seed=0, batch=64, groups=16, pool_from=None) -> dict:
    """One cell of the table: run the scene batch by batch and reduce its granules (see the docstring).
    ``pool_from`` (a): also ``pooled``, the negative fraction and β of every generation from that depth
    to T together (for a histogram that is stationary there: many more points than one cycle)."""
    from grainstress.models.registry import make_kernel, plan_from_scene
    from grainstress.observables.stationarity import Granules, restart_statistics
    s, n_d, windows = table_scene(reading, delta, t_d, width, depth, realisations, backend, device, precision, seed,
                                  pool_from=pool_from)
    plan = plan_from_scene(s)
    k = make_kernel(s, plan)
    t0 = time.perf_counter()
    granules = []
    with np.errstate(all="ignore"):
        for r0 in range(0, realisations, batch):
            granules += k.run_batch(r0, min(realisations, r0 + batch)).granules
    wall = time.perf_counter() - t0
    gr = Granules.from_batches(granules, sorted(set(plan.hist_depths)))
    edges = np.linspace(0.0, plan.hist_umax, plan.hist_bins + 1)
    st = restart_statistics(gr, n_d=n_d, windows=windows, generation_depth=plan.tau0,
                            nominal_means=plan.nominal_means, edges=edges, u_mins=U_MINS, groups=groups)
    prof = st.pop("profile")
    if pool_from:
        span = plan.height - int(round(2.0 * pool_from))
        st["pooled"] = {"from_a": pool_from, **restart_statistics(
            gr, n_d=span, windows=[plan.height], generation_depth=plan.tau0, nominal_means=plan.nominal_means,
            edges=edges, u_mins=U_MINS, groups=groups)["windows"][0]}
    cycles = np.arange(n_d, plan.height + 1, n_d)
    cyc = [float(np.mean(prof[c - n_d:c])) for c in cycles]          # var(u) averaged over each cycle
    return {"reading": reading, "delta": delta, "t_d": t_d, "n_d": n_d, "width": width, "depth_a": depth,
            "realisations": realisations, "backend": backend, "device": device, "precision": precision,
            "seed": seed, "wall_s": wall, "point_generations": realisations * width * plan.height,
            "cycle_depth_a": (cycles * plan.tau0).tolist(), "cycle_var_u": cyc, **st}


def early_alpha(row) -> tuple[float, float]:
    """α' = ln(v(T/2)/v(T/4))/ln 2 from the stored windows, its error propagated from theirs as if
    independent (they are positively correlated, so this overstates it)."""
    (v1, e1), (v2, e2) = row["windows"][0]["var_u"], row["windows"][1]["var_u"]
    t1, t2 = row["windows"][0]["generation"], row["windows"][1]["generation"]
    with np.errstate(all="ignore"):
        return float(np.log(v2 / v1) / np.log(t2 / t1)), float(np.hypot(e1 / v1, e2 / v2) / np.log(t2 / t1))


def verdict(row) -> str:
    """"yes" (α within 3 errors of 0), "settling" (α > 0 by more than 3 errors but below α' = the drift
    between T/4 and T/2 by more than 3 errors of both), "no" (still broadening as fast), "diverges"
    (non-finite or var(u) > 10⁶)."""
    a, e = row.get("alpha", (float("nan"), float("nan")))
    v = row["windows"][-1]["var_u"][0]
    if not (np.isfinite(a) and np.isfinite(v)) or v > 1e6:
        return "diverges"
    if not np.isfinite(e):
        return "?"
    if abs(a) <= 3 * e:
        return "yes"
    if a < 0:
        return "shrinks"
    a1, e1 = early_alpha(row)
    return "settling" if a < a1 - 3 * np.hypot(e, e1) else "no"


def _beta(v):
    """A β worth printing: a fit away from the estimator's bounds with a finite error below its value."""
    if v is None or not (0.2 < v[0] < 15.0) or (np.isfinite(v[1]) and v[1] > 0.5 * v[0]):
        return None
    return v


def _pm(v, digits=3) -> str:
    if v is None:
        return "—"
    x, e = v
    if not np.isfinite(x) or abs(x) > 1e6:
        return "∞" if np.isfinite(x) or np.isinf(x) else "NaN"
    if not np.isfinite(e):
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g} ± {e:.2g}"


def markdown(path: str) -> str:
    """The tables of a ``--table`` run: one per reading, rows (Δ, t_D)."""
    rows = [json.loads(line) for line in open(path) if line.strip()]
    out = []
    for reading in dict.fromkeys(r["reading"] for r in rows):
        sel = sorted((r for r in rows if r["reading"] == reading), key=lambda r: (r["delta"], r["t_d"]))
        r0 = sel[0]
        w = [f"{x['depth_a']:g}a" for x in r0["windows"]]
        out += [f"**{reading}** (width {r0['width']}, {r0['realisations']} realisations, {r0['backend']}/"
                f"{r0['device']}; windows: the restart cycles ending at {', '.join(w)})", "",
                f"| Δ | t_D | var(u) {w[0]} | var(u) {w[1]} | var(u) {w[2]} | α' | α | stationary | negative "
                f"{w[2]} | β(u ≥ 1.5) {w[2]} | β(u ≥ 2) {w[2]} | s |",
                "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in sel:
            win = r["windows"]
            last = win[-1]
            out.append(f"| {r['delta']:g} | {r['t_d']:g} | " + " | ".join(_pm(x["var_u"]) for x in win)
                       + f" | {_pm(early_alpha(r), 2)} | {_pm(r.get('alpha'), 2)} | {verdict(r)} | "
                       f"{_pm(last['negative'], 2)} | {_pm(_beta(last.get('beta_1.5')))} | "
                       f"{_pm(_beta(last.get('beta_2')))} | {r['wall_s']:.0f} |")
        out.append("")
    pooled = [r for r in rows if "pooled" in r]
    if pooled:
        out += ["Pooled over every generation from a depth to T (the histogram stationary there):", "",
                "| reading | Δ | t_D | width × T, realisations | pooled depths | var(u) at T | α | negative | "
                "β(u ≥ 1.5) | β(u ≥ 2) |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in pooled:
            q = r["pooled"]
            out.append(f"| {r['reading']} | {r['delta']:g} | {r['t_d']:g} | {r['width']} × {r['depth_a']:g}a, "
                       f"{r['realisations']} | {q['from_a']:g}-{r['depth_a']:g}a | {_pm(r['windows'][-1]['var_u'])} | "
                       f"{_pm(r.get('alpha'), 2)} | {_pm(q['negative'], 2)} | {_pm(_beta(q.get('beta_1.5')))} | "
                       f"{_pm(_beta(q.get('beta_2')))} |")
        out.append("")
    return "\n".join(out)


def plot(path: str, png: str) -> str:
    """var(u) per restart cycle against depth for every run of a ``--table`` OUT: a panel per (Δ, reading),
    a line per t_D (error bars are in the table; the lines are the pooled values)."""
    from matplotlib.figure import Figure
    rows = [json.loads(line) for line in open(path) if line.strip()]
    readings = list(dict.fromkeys(r["reading"] for r in rows))
    deltas = sorted({r["delta"] for r in rows})
    fig = Figure(figsize=(2.6 * len(readings), 2.3 * len(deltas)), dpi=110, layout="constrained")
    ax = fig.subplots(len(deltas), len(readings), squeeze=False, sharex=True, sharey=True)
    for i, d in enumerate(deltas):
        for j, rd in enumerate(readings):
            a = ax[i, j]
            runs = sorted((r for r in rows if r["delta"] == d and r["reading"] == rd), key=lambda r: r["t_d"])
            if not runs:
                a.set_visible(False)
                continue
            for r in runs:
                v = np.asarray(r["cycle_var_u"], dtype=float)
                ok = np.isfinite(v) & (v < 1e6)
                a.plot(np.asarray(r["cycle_depth_a"])[ok], v[ok], lw=0.9, label=f"t_D = {r['t_d']:g}a")
            a.set_xscale("log")
            a.set_yscale("log")
            a.set_title(f"{rd}, Δ = {d:g}", fontsize=8)
            if i == len(deltas) - 1:
                a.set_xlabel("depth t (a)", fontsize=8)
            if j == 0:
                a.set_ylabel("var(u) per cycle", fontsize=8)
    ax[0, 0].legend(fontsize=6, frameon=False)
    fig.savefig(png)
    return png


def table(args) -> None:
    size = TABLE_SIZES[args.size]
    readings = args.readings.split(",") if args.readings else list(READINGS)
    deltas = [float(x) for x in args.deltas.split(",")] if args.deltas else list(TABLE_DELTA)
    tds = [float(x) for x in args.restart_depths.split(",")] if args.restart_depths else list(TABLE_TD)
    backend = args.backend if args.backend != "numpy" or args.size != "gpu" else size["backend"]
    device = args.device if args.device != "cpu" or args.size != "gpu" else size["device"]
    width = args.table_width or size["width"]
    depth = args.depth or size["depth"]
    realisations = args.table_realisations or size["realisations"]
    done = set()
    try:                                    # resume: the runs already in OUT are not repeated
        with open(args.out) as f:
            done = {(r["reading"], r["delta"], r["t_d"], r["width"], r["depth_a"], r["realisations"],
                     r.get("pooled", {}).get("from_a"))
                    for r in map(json.loads, filter(str.strip, f))}
    except FileNotFoundError:
        pass
    with open(args.out, "a") as f:
        for reading in readings:
            for delta in deltas:
                for t_d in tds:
                    if (reading, delta, t_d, width, depth, realisations, args.pool_from) in done:
                        continue
                    row = table_run(reading, delta, t_d, width, depth, realisations, backend, device,
                                    args.precision, args.seed, size["batch"], pool_from=args.pool_from)
                    f.write(json.dumps(row) + "\n")
                    f.flush()
                    last = row["windows"][-1]
                    print(f"{reading:22s} Δ={delta:<5g} t_D={t_d:<4g} var(u)={_pm(last['var_u'])} "
                          f"α={_pm(row.get('alpha'), 2)} ({verdict(row)}) neg={_pm(last['negative'], 2)} "
                          f"β1.5={_pm(last.get('beta_1.5'))} [{row['wall_s']:.0f} s]", flush=True)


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
    ap.add_argument("--table", action="store_true", help="the restart readings' stationarity table (OUT: JSON lines, "
                    "appended)")
    ap.add_argument("--markdown", action="store_true", help="print the tables of a --table OUT")
    ap.add_argument("--plot", default=None, metavar="PNG", help="draw var(u) against depth of a --table OUT")
    ap.add_argument("--size", choices=sorted(TABLE_SIZES), default="cpu", help="--table: problem size")
    ap.add_argument("--readings", default=None, help=f"--table: comma-separated subset of {','.join(READINGS)}")
    ap.add_argument("--deltas", default=None, help="--table: comma-separated Δ (default 0.05,0.1,0.2)")
    ap.add_argument("--restart-depths", default=None, help="--table: comma-separated t_D (default 1,2,5,10,20,50)")
    ap.add_argument("--table-width", type=int, default=None, help="--table: silo width (default: the size's)")
    ap.add_argument("--depth", type=float, default=None, help="--table: depth T in a (default: the size's)")
    ap.add_argument("--table-realisations", type=int, default=None, help="--table: realisations (default: the size's)")
    ap.add_argument("--pool-from", type=float, default=None, help="--table: also pool the histograms of every "
                    "generation from this depth (a) to T (for β of a stationary histogram)")
    args = ap.parse_args(argv)
    if args.markdown:
        print(markdown(args.out))
        return
    if args.plot:
        print(plot(args.out, args.plot))
        return
    if args.table:
        table(args)
        return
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
