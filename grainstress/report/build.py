"""Build the report: run every figure maker, write PNGs and ``report.md``."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from grainstress.report import disorder_figures, layer_figures, notension_figures, pile_figures, scalar_figures
from grainstress.report import cone_figures, restart_figures, tensorial_figures
from grainstress.report import tail_figures
from grainstress.report.figure import Figure

# The paper's figures, in the paper's order.  A figure whose model is not
# simulated yet would be listed in PENDING with the reason.
FIGURES: dict[str, Callable[[str, Path], Figure]] = {
    "repscalar": scalar_figures.repscalar,
    "CFCfig": scalar_figures.CFCfig,
    "CSCfig": scalar_figures.CSCfig,
    "pep": pile_figures.pep,
    "Gwdfig": disorder_figures.Gwdfig,
    "Gsdfig": disorder_figures.Gsdfig,
    # not a figure of the paper: eq. coeff1 where its approximation holds (issue 17, part 2)
    "coeff1": cone_figures.coeff1,
    "Cvectfig": disorder_figures.Cvectfig,
    "corr3D": layer_figures.corr3D,
    "green": tensorial_figures.green,
    "histo3leg": tensorial_figures.histo3leg,
    # not a figure of the paper: its claim of section numerics that the restarted network's histograms
    # become stationary, under each reading of the restart (issue 17, part 1)
    "restarts": restart_figures.restarts,
    # not a figure of the paper: its open question of section numerics (issue 17, part 4)
    "notension": notension_figures.notension,
    # not a figure of the paper: how far out in the tail β of bounded q shows (issue 17, part 3)
    "tail": tail_figures.tail,
}
PENDING: dict[str, str] = {}


def build_report(out_dir: str | Path, size: str = "ci", only: list[str] | None = None) -> list[Figure]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = [maker(size, out) for name, maker in FIGURES.items() if not only or name in only]
    lines = ["# grainstress report: the paper's figures", "",
             f"Size: `{size}`. Each figure shows the simulation beside its theory curve; figures marked "
             "*theory only* wait for the model to be simulated.", ""]
    for f in figs:
        tag = "" if f.simulated else " *(theory only)*"
        lines += [f"## {f.name}{tag}", "", f"![{f.name}]({f.path.name})", "", f.caption, ""]
    for name, why in PENDING.items():
        if not only or name in only:
            lines += [f"## {name} *(pending)*", "", why, ""]
    (out / "report.md").write_text("\n".join(lines))
    return figs
