"""What accuracy costs in time: error against wall time as each knob varies.

Every study runs real scenes and measures one observable's error against an
exact or converged reference:

* ``response_width``: the variance of the averaged response at depth d
  against the exact lattice value (N²-1)/12·(d-1) (eq. ``Q2``: <G> = G0);
  knobs: realisations, precision.
* ``tail``: the exponential rate of P(u) (Gamma law: slope -N of
  ln(P/u^(N-1)) on u in [1.5, 4.5]) deep in the silo; knobs: realisations,
  histogram binning.  Its floor is the finite-depth bias (~1/√d).
* ``conservation``: the relative error of the bottom-row total weight after
  10^5 rows (exact: W·d·w_g); knob: precision.
* ``resolution``: the approach to the continuum limit — the averaged
  response at a fixed physical depth L on lattices of n rows per unit
  length against the continuum G0 (eq. ``realG0``); knob: n.
* ``rng``: Philox rounds (``run.rng``): 10 (Random123's default) against 7
  (the fewest that pass BigCrush), on the response width; knob: rounds.

Each row: study, knob, value, error, its statistical error bar, wall time.
The Pareto frontier of each study is the set of rows that no other row
beats in both error and time.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from grainstress.observables.layout import response_x

from .accuracy_plot import plot_rows

SIZES = {
    "ci": dict(R=[32, 128, 512], W=128, H=128, bins=[20, 40, 80], cons_rows=2000, res_n=[8, 16, 32]),
    "cpu": dict(R=[64, 256, 1024, 4096], W=256, H=256, bins=[20, 40, 80, 160, 320], cons_rows=100_000,
                res_n=[8, 16, 32, 64]),
    "gpu": dict(R=[256, 1024, 4096, 16384, 65536], W=256, H=512, bins=[20, 40, 80, 160, 320, 640],
                cons_rows=100_000, res_n=[8, 16, 32, 64, 128]),
}


def _run(d, backend):
    import grainstress

    d = {**d, "run": {**d.get("run", {}), "backend": backend}}
    s = grainstress.Scene.from_dict(d)
    # warm-up with one granule: compiled kernels are cached on the plan, so the timed run below
    # measures the simulation, not Taichi/Warp compilation
    grainstress.run(s.replace(**{"ensemble.realisations": 32}))
    t0 = time.perf_counter()
    res = grainstress.run(s)
    return res, time.perf_counter() - t0


def response_width(cfg, backend):
    rows = []
    H, W = cfg["H"], cfg["W"]
    exact = (2 ** 2 - 1) / 12 * (H - 1)
    for precision in ("float64", "float32"):
        for R in cfg["R"]:
            res, wall = _run({"silo": {"width": W, "height": H}, "ensemble": {"realisations": R, "seed": 1},
                              "observe": {"profile": False, "response": {"depths": [H], "samples": 0}},
                              "run": {"precision": precision}}, backend)
            var, err_bar = _response_width(res, H)
            rows.append(_row("response_width", f"realisations ({precision})", R, abs(var - exact) / exact,
                             err_bar / exact, wall, extra={"precision": precision}))
    return rows


def _response_width(res, H):
    """(width² of the averaged response at depth H, its error bar by first-order propagation)."""
    ds = res.dataset
    g = ds.response_mean.sel(response_depth=H).values
    x = response_x(res.plan, H)
    m1 = (g * x).sum()
    var = (g * x * x).sum() - m1 ** 2
    sem = ds.response_sem.sel(response_depth=H).values
    return float(var), float(np.sqrt(((x * x - var) ** 2 * sem ** 2).sum()))


def tail(cfg, backend):
    rows = []
    W, H = cfg["W"], 4 * cfg["H"]
    for bins in cfg["bins"]:
        for R in cfg["R"][:3]:
            res, wall = _run({"silo": {"width": W, "height": H}, "ensemble": {"realisations": R, "seed": 2},
                              "observe": {"depths": [H], "histogram": {"bins": bins, "u_max": 6.0},
                                          "profile": False}}, backend)
            slope, sd = _tail_slope(res.dataset.sel(hist_depth=H), N=2)
            rows.append(_row("tail", f"realisations x bins={bins}", R, abs(slope + 2.0) / 2.0, sd / 2.0, wall,
                             extra={"bins": bins}))
    return rows


def _tail_slope(ds, N):
    u, n, p = ds.w_bin.values, ds.hist_counts.values, ds.hist_density.values
    m = (u > 1.5) & (u < 4.5) & (n > 5)
    if m.sum() < 3:
        return np.nan, np.nan
    (slope, _), cov = np.polyfit(u[m], np.log(p[m] / u[m] ** (N - 1)), 1, w=np.sqrt(n[m]), cov=True)
    return float(slope), float(np.sqrt(cov[0, 0]))


def conservation(cfg, backend):
    rows = []
    H = cfg["cons_rows"]
    for precision in ("float64", "float32"):
        res, wall = _run({"silo": {"width": 64, "height": H}, "ensemble": {"realisations": 32, "seed": 3},
                          "observe": {"profile": True}, "run": {"precision": precision}}, backend)
        ds = res.dataset
        mean = ds.profile_mean.values
        rel = np.abs(mean - ds.depth.values) / ds.depth.values
        rows.append(_row("conservation", "precision", precision, float(rel[-1]), 0.0, wall,
                         extra={"max_over_depth": float(rel.max()), "rows": H}))
    return rows


def resolution(cfg, backend):
    from grainstress.theory import G0, lattice_D0

    rows = []
    L = 4.0   # physical depth; x in units where the lattice spacing is 1/n
    for n in cfg["res_n"]:
        H = int(L * n) + 1
        W = max(64, int(8 * np.sqrt(H)) * 2)
        res, wall = _run({"silo": {"width": W, "height": H}, "model": {"q": {"family": "fixed"}},
                          "ensemble": {"realisations": 1, "seed": 4},
                          "observe": {"profile": False, "response": {"depths": [H], "samples": 0}}}, backend)
        x = response_x(res.plan, H)
        g = res.dataset.response_mean.sel(response_depth=H).values
        # lattice sites of one row are 1 column apart; the kernel lives on every other half-column
        dens = g / 1.0
        cont = G0(x, H - 1, lattice_D0(2))
        err = float(np.abs(dens - cont).max() / cont.max())
        rows.append(_row("resolution", "rows per unit depth", n, err, 0.0, wall, extra={"rows": H}))
    return rows


def rng(cfg, backend):
    """Philox rounds (``run.rng``): the response width at the same size with 10 and 7 rounds.

    The error is against the exact lattice width, so a generator whose numbers were
    correlated enough to matter would show up as an error beyond the error bar; the
    wall time shows what the three saved rounds buy on this backend.
    """
    rows = []
    H, W, R = cfg["H"], cfg["W"], cfg["R"][-2]
    exact = (2 ** 2 - 1) / 12 * (H - 1)
    for name, rounds in (("philox4x32-10", 10), ("philox4x32-7", 7)):
        res, wall = _run({"silo": {"width": W, "height": H}, "ensemble": {"realisations": R, "seed": 1},
                          "observe": {"profile": False, "response": {"depths": [H], "samples": 0}},
                          "run": {"precision": "float32", "rng": name}}, backend)
        var, err_bar = _response_width(res, H)
        rows.append(_row("rng", "Philox rounds", rounds, abs(var - exact) / exact, err_bar / exact, wall,
                         extra={"rng": name, "realisations": R}))
    return rows


STUDIES = {"response_width": response_width, "tail": tail, "conservation": conservation,
           "resolution": resolution, "rng": rng}


def _row(study, knob, value, error, err_bar, wall, extra=None):
    return {"study": study, "knob": knob, "value": value, "error": error, "error_bar": err_bar,
            "wall_s": wall, **(extra or {})}


def pareto(rows):
    """Rows not beaten by another row of the same study in both error and wall time.

    The error compared is the upper bound error + error_bar: a noisy point that is
    close to the reference by luck must not look like a good setting.
    """
    out = []

    def bound(r):
        return r["error"] + r["error_bar"]

    for r in rows:
        if not np.isfinite(r["error"]):
            continue
        beaten = any(o is not r and o["study"] == r["study"] and np.isfinite(o["error"])
                     and bound(o) <= bound(r) and o["wall_s"] <= r["wall_s"]
                     and (bound(o) < bound(r) or o["wall_s"] < r["wall_s"]) for o in rows)
        if not beaten:
            out.append(r)
    return out


def run_accuracy(args):
    from grainstress.backends.select import cuda_present

    size = args.size or ("gpu" if cuda_present() else "cpu")
    cfg = SIZES[size]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in (args.studies.split(",") if args.studies else STUDIES):
        t0 = time.perf_counter()
        rows += STUDIES[name](cfg, args.backend)
        print(f"{name}: {time.perf_counter() - t0:.1f} s", flush=True)
        _write(out, size, args.backend, rows)    # after every study: a time-limited run keeps what it did
    print((out / "accuracy.md").read_text())


def _write(out, size, backend, rows):
    front = pareto(rows)
    for r in rows:
        r["pareto"] = r in front
    (out / "accuracy.json").write_text(json.dumps({"size": size, "backend": backend, "rows": rows},
                                                  indent=1, default=str))
    (out / "accuracy.md").write_text(_markdown(size, backend, rows))
    plot_rows(rows, out / "accuracy.png", f"What accuracy costs in time ({size} sizes, backend {backend})")


def _markdown(size, backend, rows):
    lines = [f"# Accuracy against wall time ({size} sizes, backend {backend})", "",
             "| study | knob | value | error | ± | wall s | on the Pareto frontier |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['study']} | {r['knob']} | {r['value']} | {r['error']:.3g} | {r['error_bar']:.2g} | "
                     f"{r['wall_s']:.2f} | {'yes' if r.get('pareto') else ''} |")
    return "\n".join(lines) + "\n"
