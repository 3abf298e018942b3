"""Figures written to files: which observable a results file can show, the one that fits its
scene, and PNGs drawn on a bare :class:`matplotlib.figure.Figure` (no backend selected, no pyplot
state left behind, so the CLI and a notebook can call these alike).
"""
from __future__ import annotations

from pathlib import Path

from grainstress.plot._axes import FIGSIZE, results_of
from grainstress.plot.fields import correlation, pressure, profile, response
from grainstress.plot.histogram import histogram

# observable -> (figure function, the variable it needs, the scene key that observes it)
FIGURES = {
    "histogram": (histogram, "hist_density", "observe.histogram"),
    "response": (response, "response_mean", "observe.response"),
    "profile": (profile, "profile_mean", "observe.profile"),
    "pressure": (pressure, "pressure_mean", "observe.pressure"),
    "correlation": (correlation, "correlation", "observe.correlation"),
}
# the figure that fits a scene: a pile's pressure profile first, then P(u), the response, ...
PREFERENCE = ("pressure", "histogram", "response", "correlation", "profile")


def available(results) -> list[str]:
    """The observables the results can show, in :data:`FIGURES` order."""
    ds = results_of(results).dataset
    return [w for w, (_, var, _) in FIGURES.items() if var in ds]


def default_what(results) -> str | None:
    """The figure that fits the scene (a pile's pressure profile, else P(u), ...); ``None``: none."""
    have = available(results)
    return next((w for w in PREFERENCE if w in have), None)


def check_what(results, what: str) -> None:
    """Refuse an unknown observable or one the results lack, in one line naming the key."""
    if what not in FIGURES:
        raise ValueError(f"--what: must be one of {', '.join(FIGURES)}, got {what!r}")
    have = available(results)
    if what not in have:
        raise ValueError(f"the results hold no {what} (set {FIGURES[what][2]} in the scene); "
                         f"they hold: {', '.join(have) or 'nothing to plot'}")


def save(results, path: str | Path, what: str | None = None, dpi: int = 150) -> Path | None:
    """Write the figure of ``what`` (default: :func:`default_what`) to ``path``; ``None`` if none fits."""
    from matplotlib.figure import Figure

    res = results_of(results)
    what = what or default_what(res)
    if what is None:
        return None
    check_what(res, what)
    fig = Figure(figsize=FIGSIZE, layout="constrained")
    FIGURES[what][0](res, ax=fig.add_subplot())
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def plot_histograms(res, path: str | Path) -> Path | None:
    """Save P(u) at every histogram depth to ``path``; ``None`` if the results hold no histogram."""
    return save(res, path, "histogram") if "histogram" in available(res) else None
