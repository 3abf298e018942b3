"""The far tail of bounded q: the local exponent β_loc(u) of P(U > u) deep in a periodic silo.

Section 2.1 (after eq. ``recu``): with every transmission coefficient q <= q_max < 1 the weight
distribution has a tail faster than exponential, ln P(w) ~ -w^β with β = ln N / ln(N q_max)
(1.47 for q_max = 0.8, N = 2).  It is a large-w statement: the local exponent
β_loc(u) = d ln(-ln S) / d ln u of the survival function S(u) = P(U > u), u = w/<w>_d, approaches β
only as 1/ln S (:mod:`grainstress.observables.tail_slope`), so the asymptote shows only where S is
very small, and every decade of S costs ten times the sites.

For each case (N legs, q_max; the scene's ``model.q = {family = "bounded", q_max}``) this runs the
q-model on a periodic silo ``width`` = 64 columns wide (at these depths the tail does not depend on
the width: benchmarks/RESULTS.md §4c) and ``depth`` rows deep in float32 (the accuracy study,
``python -m benchmarks accuracy``: float32 and float64 agree within the statistical error), with the
histogram of u at depths depth/4, depth/2 and depth in bins of 1/64 on [0, 8) (S is exact at every
bin edge; the over-flow counts in S).  The run's batches are fixed (``ensemble.batch``), and the
pooled counts are taken after each of ``groups`` runs of consecutive batches: ``groups`` independent
sub-ensembles, whose delete-one jackknife gives every error bar.

The distribution of u approaches its d -> ∞ limit slowly, with a bias ∝ 1/√d (the uniform top row's
zero variance decays diffusively; tests/validation/test_exptail_gamma_law.py), which at d = 256 is
still several times the statistical error of β_loc.  So β_loc is also extrapolated, window by window,
by the least-squares line β_loc(d) = β_∞ + b/√d through the three depths (refitted in every
leave-one-out sample); the parabola in 1/√d through the three depths (adding the c/d term) is
reported beside it as its systematic check.  N = 3 runs at half N = 2's depth: its bias coefficient
is about half.
Beside it, deterministically, the mean-field fixed point of eq. ``recu`` for the same q law (each of
the N incoming q's distributed as λ·Beta(1, N-1) + (1-λ)/N, λ = (q_max - 1/N)/(1 - 1/N);
:func:`grainstress.theory.meanfield.mean_field_fixed_point`, direct convolution: accurate to
S ~ 1e-300) over the same windows and, as a curve, far beyond the simulated range.

Sizes (``--size``): ``ci`` (one case, N = 2, q_max = 0.8; 2^21 sites at depth 256: the test's),
``cpu`` (the four cases, 2^24 sites) and ``gpu`` (the four cases, 1.02e10 sites at depth 256 for
N = 2 and 128 for N = 3: S down to ~1e-8 with 100 sites beyond, ~1e-9 with 10; 2.6e12 and 1.3e12
site-updates).  Each case's wall
time and site-updates go into the output, as an example of what accuracy costs in time.

The scene, the simulation, the analysis and the mean field are :mod:`grainstress.far_tail` (also
``grainstress report``'s figure ``tail``); this module adds the tables, the plot, the JSON and the CLI.

Output in ``--out``: ``far_tail.json`` (every number, the batch groups' counts included),
``far_tail.md`` (the tables), ``far_tail.png`` (β_loc against u, the asymptote marked).  JSON and
markdown are rewritten after every case, and a SIGTERM (``timeout``) ends the run after writing what
is done, so a cut-short run still returns its finished cases.
"""
from __future__ import annotations

import argparse
import json
import signal
import time
from pathlib import Path

import numpy as np

# the simulation and its analysis (shared with ``grainstress report``'s figure ``tail``); re-exported here
from grainstress.far_tail import (BINS, CASES, MIN_SITES, SIZES, U_LO, U_MAX, WINDOW,  # noqa: F401
                                  analyse, bounded_q_law, extrapolate, hist_depths, mean_field, mf_counts,
                                  scene_dict, simulate)


class Stop(Exception):
    """Raised by the SIGTERM handler: write what is done and end."""


def _fmt(v, e=None, digits=3):
    if v is None or not np.isfinite(v):
        return "—"
    return f"{v:.{digits}f}" if e is None or not np.isfinite(e) else f"{v:.{digits}f} ± {e:.{digits}f}"


def _last(c: dict):
    """(S at the upper edge of the last window shown at the deepest depth, the error of β_∞ there)."""
    a = c["analysis"]
    D = a["depth"][str(max(c["depths"]))]
    idx = np.where(np.asarray(D["usable"]))[0]
    if not idx.size:
        return np.nan, np.nan
    i = idx[-1]
    return D["S_hi"][i], a["inf_err_S"][i]


def markdown(doc: dict) -> str:
    lines = [f"# The far tail of bounded q (size {doc['size']}, backend {doc['backend']})", "",
             "β_loc(u) = d ln(-ln S)/d ln u, S(u) = P(U > u), least squares over the bin edges of windows of "
             f"{WINDOW} in ln u; ± the delete-one jackknife over {doc['groups']} independent groups of "
             "batches; d → ∞: the intercept of the least-squares line β_loc(d) = β_∞ + b/√d through the three "
             "depths (with 1/d: the parabola in 1/√d through them, the line's systematic check); density: the "
             "same of ln(-ln P) over 4 sub-bins; mean field: eq. `recu`'s fixed point on the same windows. "
             f"Windows shown: >= {MIN_SITES} pooled sites beyond them at the deepest depth.", "",
             "## Cost", "", "| N | q_max | β (paper) | width × realisations | depth | sites at depth | site-updates | "
             "wall s | warm-up s | G updates/s | smallest S shown | error of β_∞ there | backend / device / scheme |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in doc["cases"]:
        S_last, e_last = _last(c)
        lines.append(f"| {c['N']} | {c['q_max']:g} | {c['analysis']['beta']:.3f} | {c['width']} × {c['realisations']} | "
                     f"{c['depth']} | {c['sites_per_depth']:.3g} | {c['site_updates']:.3g} | {c['wall_s']:.1f} | "
                     f"{c['warmup_s']:.1f} | {c['site_updates'] / c['wall_s'] / 1e9:.3g} | {S_last:.1e} | "
                     f"{_fmt(e_last)} | {c['backend']} / {c['device']} / {c['scheme']} |")
    for c in doc["cases"]:
        a = c["analysis"]
        ds = sorted(c["depths"], reverse=True)
        D = [a["depth"][str(d)] for d in ds]
        has_mf = "mf_S" in a
        lines += ["", f"## N = {c['N']}, q_max = {c['q_max']:g}: β = {a['beta']:.3f}", "",
                  "| u window | S(u_hi) | sites beyond | " + " | ".join(f"β_loc(S), d = {d}" for d in ds)
                  + " | β_loc(S), d → ∞ | β_loc(S), d → ∞ with 1/d | mean field β_loc(S) | β_loc(P), d → ∞ | "
                  "mean field β_loc(P) |",
                  "| --- | --- | --- | " + " | ".join("---" for _ in ds) + " | --- | --- | --- | --- | --- |"]
        for i, (lo, hi) in enumerate(a["windows"]):
            if not D[0]["usable"][i]:
                continue
            inf = [_fmt(a[k][i], a[e][i]) if a["inf_usable"][i] and k in a else "—"
                   for k, e in (("inf_S", "inf_err_S"), ("inf2_S", "inf2_err_S"), ("inf_P", "inf_err_P"))]
            lines.append(f"| [{lo:.2f}, {hi:.2f}) | {D[0]['S_hi'][i]:.2e} | {D[0]['tail_sites'][i]:.3g} | "
                         + " | ".join(_fmt(x["beta_S"][i], x["err_S"][i]) for x in D)
                         + f" | {inf[0]} | {inf[1]} | {_fmt(a['mf_S'][i]) if has_mf else '—'} | {inf[2]} | "
                         f"{_fmt(a['mf_P'][i]) if has_mf else '—'} |")
    return "\n".join(lines) + "\n"


def plot(doc: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    cases = doc["cases"]
    Ns = sorted({c["N"] for c in cases})
    qs = sorted({c["q_max"] for c in cases}, reverse=True)
    fig, axes = plt.subplots(len(Ns), len(qs), figsize=(5.4 * len(qs), 4.0 * len(Ns)), squeeze=False)
    for c in cases:
        ax = axes[Ns.index(c["N"])][qs.index(c["q_max"])]
        a = c["analysis"]
        win = np.asarray(a["windows"])
        um = np.sqrt(win[:, 0] * win[:, 1])
        d_hi, d_lo = max(c["depths"]), min(c["depths"])
        for d, style in ((d_lo, dict(fmt="o", color="C0", ms=3, mfc="none", alpha=0.45)),
                         (d_hi, dict(fmt="o", color="C0", ms=4))):
            D = a["depth"][str(d)]
            ok = np.asarray(D["usable"], dtype=bool)
            ax.errorbar(um[ok], np.asarray(D["beta_S"])[ok], np.asarray(D["err_S"])[ok], capsize=2, lw=1,
                        label=f"simulation, d = {d}", **style)
        ok = np.asarray(a["inf_usable"], dtype=bool)
        ax.errorbar(um[ok] * 1.01, np.asarray(a["inf_S"])[ok], np.asarray(a["inf_err_S"])[ok], fmt="s", color="C2",
                    ms=4, capsize=2, lw=1, label=r"simulation, $d\to\infty$ ($1/\sqrt{d}$ fit)")
        if "inf2_S" in a:                          # the parabola's check, where it is not mere noise
            ok2 = ok & (np.asarray(a["inf2_err_S"], dtype=float) < 0.25)
            ax.errorbar(um[ok2] * 1.02, np.asarray(a["inf2_S"])[ok2], np.asarray(a["inf2_err_S"])[ok2], fmt="s",
                        color="C2", mfc="none", ms=3, capsize=1.5, lw=0.7, alpha=0.6,
                        label=r"simulation, $d\to\infty$ (with $1/d$)")
        mf = c.get("mean_field")
        if mf is not None:
            u, S, b = map(np.asarray, (mf["u"], mf["S"], mf["beta_loc"]))
            keep = (u >= U_LO) & (S > 1e-40)
            ax.plot(u[keep], b[keep], "k-", lw=1.2, label="mean-field fixed point (eq. recu)")
            for target in (1e-3, 1e-6, 1e-9, 1e-15, 1e-30):
                j = int(np.argmax(S < target))
                if S[j] < target and keep[j]:
                    ax.plot(u[j], b[j], "k|", ms=8)
                    ax.annotate(f"$S=10^{{{int(round(np.log10(target)))}}}$", (u[j], b[j]), fontsize=7,
                                xytext=(2, 5), textcoords="offset points")
        ax.axhline(a["beta"], color="C3", ls=":", lw=1.2,
                   label=r"$\beta = \ln N/\ln(Nq_{max})$" + f" = {a['beta']:.2f}")
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator([1.25, 1.5, 2, 3, 4, 6, 8, 10, 16]))
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_title(f"N = {c['N']}, $q_{{max}}$ = {c['q_max']:g}: {c['sites_per_depth']:.2g} sites, "
                     f"{c['wall_s']:.0f} s ({c['backend']}/{c['device']})", fontsize=9)
        ax.set_xlabel("u = w/<w>")
        ax.set_ylabel(r"$\beta_{loc}(u) = d\ln(-\ln S)/d\ln u$")
        ax.legend(fontsize=7, loc="upper right")
    for ax in axes.ravel():
        if not ax.has_data():
            ax.set_visible(False)
    fig.suptitle(f"far tail of bounded q ({doc['size']} size); errors: jackknife over "
                 f"{doc['groups']} independent groups of realisations", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _enc(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(type(o))


def write(doc: dict, out: Path, figure: bool = True) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "far_tail.json").write_text(json.dumps(doc, default=_enc, separators=(",", ":")))
    (out / "far_tail.md").write_text(markdown(doc))
    if figure and doc["cases"]:
        plot(doc, out / "far_tail.png")


def run(size: str = "cpu", out: str | Path | None = "benchmarks/results/far-tail", backend: str = "auto",
        cases=None, width: int | None = None, depth: int | None = None, batches: int | None = None,
        mean_field_curves: bool = True, figure: bool = True, warmup: bool = True, batch: int | None = None) -> dict:
    """Run the size's cases (or ``cases``: [(N, q_max), ...]); write the document to ``out`` (unless
    ``None``) and return it."""
    cfg = dict(SIZES[size])
    cfg.update({k: v for k, v in (("width", width), ("batch", batch), ("batches", batches)) if v is not None})
    doc = {"size": size, "backend": backend, "groups": cfg["groups"], "u_max": U_MAX, "bins": BINS,
           "window_ln_u": WINDOW, "complete": False, "cases": []}

    def stop(signum, frame):
        raise Stop()

    old = signal.signal(signal.SIGTERM, stop)
    try:
        for N, q in (cases or cfg["cases"]):
            D = depth or cfg["depth"][N]
            c = simulate(N, q, cfg["width"], D, cfg["batch"], cfg["batches"], cfg["groups"], backend,
                         warmup=warmup)
            c["analysis"] = analyse(c, None)
            doc["cases"].append(c)
            print(f"N={N} q_max={q:g}: {c['sites_per_depth']:.3g} sites at depth {D}, {c['wall_s']:.1f} s "
                  f"({c['site_updates'] / c['wall_s'] / 1e9:.3g} G/s, {c['backend']}/{c['device']}/{c['scheme']}; "
                  f"warm-up {c['warmup_s']:.1f} s)", flush=True)
            if out is not None:
                write(doc, Path(out), figure=False)
        if mean_field_curves:                      # after the simulations: a cut-short run keeps those first
            for c in doc["cases"]:
                t0 = time.perf_counter()
                mf = mean_field(c["N"], c["q_max"])
                c["analysis"] = analyse(c, mf)
                c["mean_field"] = {k: [float(f"{x:.7g}") for x in mf[k][::4]] for k in ("u", "S", "beta_loc")}
                c["mean_field"].update({
                    "iterations": mf["iterations"], "du": mf["du"], "wall_s": time.perf_counter() - t0})
        doc["complete"] = True
    except Stop:
        print("SIGTERM: writing the finished cases", flush=True)
    finally:
        signal.signal(signal.SIGTERM, old)
        if out is not None:
            write(doc, Path(out), figure=figure)
    return doc


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.far_tail", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="folder for far_tail.json, far_tail.md, far_tail.png")
    ap.add_argument("--size", choices=sorted(SIZES), default="cpu")
    ap.add_argument("--backend", default="auto")
    ap.add_argument("--cases", default=None, help="comma-separated N:q_max (default: the size's)")
    ap.add_argument("--width", type=int, default=None, help="silo width (default: the size's)")
    ap.add_argument("--depth", type=int, default=None, help="silo height = the deepest histogram depth")
    ap.add_argument("--batch", type=int, default=None, help="realisations per batch (default: the size's)")
    ap.add_argument("--batches", type=int, default=None, help="batches per case (a multiple of 16; default: the size's)")
    ap.add_argument("--no-mean-field", action="store_true", help="skip the mean-field curves")
    ap.add_argument("--replot", action="store_true",
                    help="analyse the counts in --out's JSON again and rewrite its files (no simulation)")
    a = ap.parse_args(argv)
    if a.replot:
        out = Path(a.out)
        doc = json.loads((out / "far_tail.json").read_text())
        for c in doc["cases"]:
            c["analysis"] = analyse(c, mean_field(c["N"], c["q_max"]) if "mean_field" in c else None)
        write(doc, out)
        return
    cases = [(int(n), float(q)) for n, q in (x.split(":") for x in a.cases.split(","))] if a.cases else None
    run(a.size, a.out, a.backend, cases, a.width, a.depth, a.batches, not a.no_mean_field, batch=a.batch)


if __name__ == "__main__":
    main()
