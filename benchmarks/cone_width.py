"""The extra width of the renormalised cone at depth: eq. ``ctes2``'s D_R, simulated (issue 17, part 2).

The random symmetric model with band-limited noise (the built-in scene ``coeff1``: c0² = 0.6, tan ψ = 2,
9-row blocks, antithetic pairs) on a silo ``width`` columns wide with M = ``modes`` modes (Λ = 2πM/W), unit
point load at the centre of the top row.  At each response depth t the right peak's variance less the
bare lattice's, ΔV(t) (column²), is measured in ``groups`` = 16 independent sub-ensembles (error: their
spread) and set beside the lattice's second order at the same depths
(:func:`grainstress.theory.lattice_disorder.second_order_moments` of ``random_symmetric_response``).
Where the peaks are wide beside 1/Λ (t ≫ 1/(2γ0Λ²)) ΔV grows as 2·D_R·t, D_R the lattice's extra damping
at k ≪ Λ (:func:`~grainstress.theory.lattice_disorder.born_small_k` at k = 2π/W), which is eq. ``ctes2``/2π
× (L + 3)/(L - 1) (NOTES reading 35); the slope of ΔV between the two deepest depths is compared with both.

Sizes: ``ci`` (W = 256, M = 8, depths to 161: a smoke run, NumPy, ~1 min on 2 cores), ``cpu`` (the same at
16384 realisations, Warp CPU), ``gpu`` (W = 2048, M = 64, σ = 0.084 so that |v| ≤ σ√(2M) = 0.95, depths
97 .. 1281 rows, 65536 realisations, Warp CUDA float32: 1.7e11 site-updates, 64 cosines each).  The wall
time and site-updates of each run go into the output (what accuracy costs in time).

    python -m benchmarks.cone_width --size ci|cpu|gpu --out DIR      # DIR/cone_width.json and .md
    python -m benchmarks.cone_width --size gpu --estimate            # the wall time, from 1/16 of it
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

C0SQ = 0.6
SIZES = {
    "ci": dict(width=256, modes=8, sigma=0.235, depths=(49, 97, 161), realisations=1024, backend="numpy",
               device="cpu", precision="float64"),
    "cpu": dict(width=256, modes=8, sigma=0.235, depths=(49, 97, 161), realisations=16384, backend="warp",
                device="cpu", precision="float64"),
    "gpu": dict(width=2048, modes=64, sigma=0.084, depths=(97, 321, 641, 1281), realisations=65536,
                backend="warp", device="cuda", precision="float32"),
}


def scene(size: dict):
    """The ``coeff1`` scene at the size's width, modes, σ, depths, backend and precision."""
    from grainstress.scene.library import load_scene

    W, depths = size["width"], list(size["depths"])
    return load_scene("coeff1").replace(**{
        "silo.width": W, "silo.height": max(depths), "model.modes": size["modes"], "model.sigma": size["sigma"],
        "observe.response.depths": depths, "observe.response.source": W // 2,
        "ensemble.realisations": size["realisations"], "run.backend": size["backend"],
        "run.device": size["device"], "run.precision": size["precision"]})


def measure(size: dict) -> dict:
    """ΔV(t) simulated (mean, sem over the sub-ensembles) and at second order, per depth; the slopes."""
    from grainstress.report.cone_figures import extra_width
    from grainstress.report.disorder_figures import _response_batches
    from grainstress.theory import lattice_disorder as lt

    sc = scene(size)
    m, W = sc.model, sc.silo.width
    t0 = time.perf_counter()
    sim = _response_batches(sc)
    wall = time.perf_counter() - t0
    x = sim["x"]
    rows = []
    for d in size["depths"]:
        t = d - 1
        xb, R0, R2 = lt.random_symmetric_response(C0SQ, m.sigma, m.corr_rows, t, W, m.tan_psi, modes=m.modes)
        assert np.array_equal(xb, x)
        V0, dv, born = extra_width(x, sim[d]["batch"], R0, R2, t)
        rows.append({"depth": d, "V0": V0, "sim": float(dv.mean()), "sem": float(dv.std(ddof=1) / np.sqrt(len(dv))),
                     "born": born, "groups": dv.tolist()})
    a, b = rows[-2], rows[-1]
    dt = b["depth"] - a["depth"]
    g = np.array(b["groups"]) - np.array(a["groups"])
    _, gamma = lt.born_small_k(C0SQ, m.sigma, m.corr_rows, m.tan_psi, W, m.modes)
    th = lt.coeff1_on_lattice(C0SQ, m.sigma, m.corr_rows, m.tan_psi, W, m.modes)
    return {"size": size, "wall_s": wall, "site_updates": sim["realisations"] * W * max(size["depths"]),
            "eps": th["eps"], "rows": rows,
            "slope_sim": float(g.mean() / dt), "slope_sem": float(g.std(ddof=1) / np.sqrt(len(g)) / dt),
            "slope_born": (b["born"] - a["born"]) / dt, "two_D_R_lattice": 2.0 * gamma,
            "two_D_R_ctes2_2pi": 2.0 * th["gamma"] / (2.0 * np.pi)}


def estimate(size: dict) -> float:
    """Seconds the size would take, extrapolated from one of its 16 sub-ensembles run to its second depth
    (after a tiny run that compiles the kernels); printed as it goes."""
    from grainstress import run

    sc = scene(size)
    run(sc.replace(**{"ensemble.realisations": 2, "silo.height": 9, "observe.response.depths": [9]}))
    H = sorted(size["depths"])[1]
    t0 = time.perf_counter()
    run(sc.replace(**{"ensemble.realisations": max(2, size["realisations"] // 16), "silo.height": H,
                      "observe.response.depths": [H]}))
    t = time.perf_counter() - t0
    full = t * 16 * max(size["depths"]) / H
    print(f"one sub-ensemble to depth {H}: {t:.2f} s; the whole size: ~{full:.0f} s", flush=True)
    return full


def markdown(r: dict) -> str:
    s = r["size"]
    out = [f"W = {s['width']}, M = {s['modes']} (ε = {r['eps']:.3f}), σ = {s['sigma']}, {s['realisations']} "
           f"realisations ({s['backend']} {s['device']} {s['precision']}), {r['site_updates']:.3g} site-updates "
           f"in {r['wall_s']:.1f} s", "",
           "| depth | bare V | ΔV simulated | ΔV second order |", "| --- | --- | --- | --- |"]
    out += [f"| {w['depth']} | {w['V0']:.1f} | {w['sim']:.4f} ± {w['sem']:.4f} | {w['born']:.4f} |" for w in r["rows"]]
    out += ["", f"dΔV/dt between the two deepest depths: simulated {r['slope_sim']:.3e} ± {r['slope_sem']:.1e}, "
                f"second order {r['slope_born']:.3e}; k ≪ Λ: 2 D_R on the lattice {r['two_D_R_lattice']:.3e}, "
                f"2 × eq. ctes2 / 2π {r['two_D_R_ctes2_2pi']:.3e} (column²/row)"]
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", choices=sorted(SIZES), default="ci")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/cone_width"))
    ap.add_argument("--realisations", type=int, default=0,
                    help="override the size's realisations (e.g. 1/16 of them: one sub-ensemble's cost)")
    ap.add_argument("--estimate", action="store_true",
                    help="only extrapolate the run's wall time from one sub-ensemble at the second depth")
    args = ap.parse_args(argv)
    size = dict(SIZES[args.size], **({"realisations": args.realisations} if args.realisations else {}))
    if args.estimate:
        estimate(size)
        return
    args.out.mkdir(parents=True, exist_ok=True)
    r = measure(size)
    (args.out / "cone_width.json").write_text(json.dumps(r, indent=1))
    text = markdown(r)
    (args.out / "cone_width.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
