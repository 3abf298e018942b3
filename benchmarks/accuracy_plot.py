"""The figure of ``python -m benchmarks accuracy``: one panel per study, drawn from its rows.

Each study gets the axes that show its trade-off without crowding: error against wall time where
the knob buys accuracy with time (realisations), error against the knob where time does not move
(histogram bins at a given number of realisations, lattice resolution), and two labelled bars
where the knob has two settings (precision, Philox rounds).  Error bars are the rows' statistical
error bars; on the log axes a bar that reaches zero is drawn to the bottom of the panel.  Rows on
the Pareto frontier (no other row of the study has both a smaller error + error bar and a shorter
wall time) are ringed.

``python -m benchmarks accuracy --replot RESULTS.json [--png OUT.png] [--label H100]`` redraws a
stored study without running it.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

FLOOR = 1e-17        # errors of exactly 0 sit here on the log axes
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def plot_rows(rows: list[dict], path: str | Path, title: str) -> Path:
    """Write the study figure of ``rows`` (the ``rows`` of accuracy.json) to ``path``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.5, 7.8), dpi=130, layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    panels = {"response_width": _versus_time, "tail": _versus_realisations, "conservation": _two_settings,
              "resolution": _versus_knob, "rng": _two_settings}
    used = 0
    for study, draw in panels.items():
        rs = [r for r in rows if r["study"] == study and np.isfinite(r["error"])]
        if rs:
            draw(axes[used], rs, study)
            used += 1
    for ax in axes[used:]:
        ax.axis("off")
    if used < len(axes):
        _key(axes[used])
    fig.suptitle(title, fontsize=12)
    path = Path(path)
    fig.savefig(path)
    return path


def _err(r) -> float:
    return max(float(r["error"]), FLOOR)


def _bar(r) -> tuple[float, float]:
    """(lower, upper) lengths of the error bar of ``r`` on a log axis: the lower end stops at FLOOR."""
    e, b = _err(r), float(r["error_bar"])
    return e - max(e - b, FLOOR), b


def _ring(ax, x, y) -> None:
    ax.plot(x, y, "o", ms=12, mfc="none", mec="k", mew=1.0, zorder=5)


def _decorate(ax, title: str, xlabel: str, rs) -> None:
    """Title, labels, log y limited to the panel's own errors (a bar reaching zero runs off the bottom)."""
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("relative error")
    ax.set_yscale("log")
    errs = [_err(r) for r in rs]
    ax.set_ylim(min(errs) / 4.0, 3.0 * max(_err(r) + float(r["error_bar"]) for r in rs))
    ax.grid(True, which="major", alpha=0.3)


def _series(rs):
    for i, knob in enumerate(dict.fromkeys(r["knob"] for r in rs)):
        yield i, knob, [r for r in rs if r["knob"] == knob]


def _versus_time(ax, rs, study):
    """Error against wall time, one line per knob, each point labelled with its value."""
    for i, knob, k in _series(rs):
        x = np.array([r["wall_s"] for r in k])
        y = np.array([_err(r) for r in k])
        lo, hi = np.array([_bar(r) for r in k]).T
        ax.errorbar(x, y, yerr=[lo, hi], fmt=MARKERS[i] + "-", ms=5, lw=1, capsize=2, color=COLOURS[i], label=knob)
        for j, (r, xi, yi) in enumerate(zip(k, x, y)):      # labels alternate above and below
            ax.annotate(f"{r['value']}", (xi, yi), xytext=(5, 6 if (i + j) % 2 == 0 else -13),
                        textcoords="offset points", fontsize=7.5, color=COLOURS[i])
        for r, xi, yi in zip(k, x, y):
            if r.get("pareto"):
                _ring(ax, xi, yi)
    _plain_log_x(ax)
    ax.margins(x=0.15)                                  # room for the last labels
    _decorate(ax, "response width: realisations, precision", "wall time (s)", rs)
    ax.text(0.98, 0.97, "labels: realisations", transform=ax.transAxes, ha="right", va="top", fontsize=8)
    ax.legend(fontsize=8, frameon=False, loc="lower left")


def _plain_log_x(ax) -> None:
    """A log x axis labelled at 1, 2 and 5 times the decades in plain numbers (no crowded minor labels)."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _versus_realisations(ax, rs, study):
    """Error against realisations, one line per binning, dodged sideways; the wall times in the title."""
    n = len(list(_series(rs)))
    for i, knob, k in _series(rs):
        dodge = 1.0 + 0.1 * (i - (n - 1) / 2)
        x = np.array([float(r["value"]) for r in k]) * dodge
        y = np.array([_err(r) for r in k])
        lo, hi = np.array([_bar(r) for r in k]).T
        ax.errorbar(x, y, yerr=[lo, hi], fmt=MARKERS[i % len(MARKERS)] + "-", ms=4.5, lw=0.9, capsize=2,
                    color=COLOURS[i % len(COLOURS)], label=knob.replace("realisations x ", ""))
        for r, xi, yi in zip(k, x, y):
            if r.get("pareto"):
                _ring(ax, xi, yi)
    values = sorted({float(r["value"]) for r in rs})
    ax.set_xscale("log")
    ax.set_xticks(values, [f"{v:g}" for v in values])
    ax.minorticks_off()
    walls = ", ".join(f"{np.median([r['wall_s'] for r in rs if float(r['value']) == v]):.2g}" for v in values)
    _decorate(ax, "tail rate of P(u): realisations, bins", "realisations", rs)
    ax.text(0.98, 0.97, f"wall time (s): {walls}", transform=ax.transAxes, ha="right", va="top", fontsize=8)
    ax.legend(fontsize=8, frameon=False, ncol=2, loc="lower right")


def _versus_knob(ax, rs, study):
    """Error against the knob (log-log) with its 1/knob reference; the wall times in the title."""
    x = np.array([float(r["value"]) for r in rs])
    y = np.array([_err(r) for r in rs])
    ax.plot(x, y, "o-", ms=5, lw=1, color=COLOURS[0], label=rs[0]["knob"])
    ax.plot(x, y[0] * x[0] / x, "k--", lw=0.8, label="∝ 1/n")
    for r, xi, yi in zip(rs, x, y):
        if r.get("pareto"):
            _ring(ax, xi, yi)
    ax.set_xscale("log")
    ax.set_xticks(x, [f"{v:g}" for v in x])
    wall = f"{min(r['wall_s'] for r in rs):.2g}-{max(r['wall_s'] for r in rs):.2g} s"
    _decorate(ax, "resolution: the response against the continuum G0", rs[0]["knob"], rs)
    ax.set_yticks(y, [f"{v:.2g}" for v in y])
    ax.minorticks_off()
    ax.legend(fontsize=8, frameon=False, title=f"wall time {wall}", title_fontsize=8)


def _two_settings(ax, rs, study):
    """One point per setting at categorical x, labelled with its wall time."""
    x = np.arange(len(rs))
    for i, r in enumerate(rs):
        lo, hi = _bar(r)
        ax.errorbar([i], [_err(r)], yerr=[[lo], [hi]], fmt=MARKERS[i], ms=7, capsize=4, color=COLOURS[i])
        ax.annotate(f"{r['wall_s']:.2g} s", (i, _err(r)), xytext=(10, -3), textcoords="offset points", fontsize=8.5)
        if r.get("pareto"):
            _ring(ax, i, _err(r))
    ax.set_xticks(x, [str(r["value"]) for r in rs])
    ax.set_xlim(-0.6, len(rs) - 0.4)
    what = {"conservation": "conservation: the bottom row's total weight",
            "rng": "random numbers: the response width"}.get(study, study)
    _decorate(ax, what, rs[0]["knob"], rs)


def _key(ax):
    ax.axis("off")
    ax.plot([], [], "o", ms=12, mfc="none", mec="k", label="on the Pareto frontier\n(error + bar against wall time)")
    ax.errorbar([], [], yerr=[], fmt="o", color="0.4", capsize=2, label="error bar: statistical (1 s.e.)")
    ax.legend(loc="center", fontsize=9, frameon=False)


def replot(json_path: str | Path, png: str | Path | None = None, label: str | None = None) -> Path:
    """Redraw the figure of a stored ``accuracy.json`` (beside it unless ``png`` is given)."""
    json_path = Path(json_path)
    d = json.loads(json_path.read_text())
    where = f", {label}" if label else ""
    title = f"What accuracy costs in time ({d['size']} sizes, backend {d['backend']}{where})"
    return plot_rows(d["rows"], png or json_path.with_name("accuracy.png"), title)
