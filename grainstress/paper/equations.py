"""The paper's equations by published number: LaTeX label -> equation number of Claudin, Bouchaud,
Cates & Wittmer, Phys. Rev. E 57, 4441 (1998).

The code cites equations by the labels of the paper's LaTeX source (``exptail``, ``Q1``, ``epe``),
which readers of the journal do not see; :func:`cite` puts the number beside the label:

>>> cite("exptail")
'eq. (3) [exptail]'
>>> cite("equiF1bis", "equiF2bis")
'eqs. (69), (70) [equiF1bis, equiF2bis]'
>>> number("liudiff") == number("eq5")      # one equation, two labels
True

The table is data (``equations.toml`` beside this module, listed in ``EQUATIONS.md``), derived
from the source by :func:`derive`, which numbers as LaTeX does: every ``equation`` and every row
of an ``eqnarray`` gets the next number, except starred environments and rows with
``\\nonumber``; a label on an unnumbered row of an eqnarray names the next numbered row (the
counter is stepped when the environment opens).  The paper has no appendix, so every number is
plain (no ``(A1)``).  To derive it again::

    python -m grainstress.paper.equations path/to/claudin-bouchaud-cates-wittmer-1998.tex
"""
from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TABLE = "equations.toml"

# the paper's macros for the display environments (\newcommand{\be}{\begin{equation}}, ...)
_OPEN = {r"\be": "equation", r"\bea": "eqnarray", r"\beet": "equation*", r"\beaet": "eqnarray*",
         r"\begin{equation}": "equation", r"\begin{eqnarray}": "eqnarray",
         r"\begin{equation*}": "equation*", r"\begin{eqnarray*}": "eqnarray*"}
_ENV = re.compile(r"(\\begin\{(?:equation|eqnarray)\*?\}|\\bea(?:et)?(?![A-Za-z])|\\be(?:et)?(?![A-Za-z]))"
                  r"(.*?)"
                  r"(\\end\{(?:equation|eqnarray)\*?\}|\\eea(?:et)?(?![A-Za-z])|\\ee(?:et)?(?![A-Za-z]))", re.S)
_LABEL = re.compile(r"\\label\{([^}]*)\}")


@dataclass(frozen=True)
class Equation:
    """One numbered equation: its number, its labels (possibly none), the source line where its
    environment opens, and the start of its LaTeX (for the table)."""

    number: int
    labels: tuple[str, ...]
    line: int
    latex: str


def _uncomment(tex: str) -> str:
    """The source without ``%`` comments (an escaped ``\\%`` stays)."""
    return re.sub(r"(?<!\\)%[^\n]*", "", tex)


def _snippet(row: str, limit: int = 70) -> str:
    text = " ".join(_LABEL.sub("", row).replace(r"\nonumber", "").split())
    return text if len(text) <= limit else text[: limit - 1].rstrip() + "…"


def derive(tex: str) -> list[Equation]:
    """The numbered equations of a LaTeX source, in order (see the module docstring for the rules).

    >>> [(e.number, e.labels) for e in derive(r'''\\begin{document}
    ... \\be a \\label{one} \\ee  \\beet b \\eeet
    ... \\bea c & = & d \\nonumber \\\\ \\label{two} e & = & f \\\\ g \\label{three} \\eea''')]
    [(1, ('one',)), (2, ('two',)), (3, ('three',))]
    """
    tex = _uncomment(tex)
    start = tex.find(r"\begin{document}")
    out: list[Equation] = []
    for m in _ENV.finditer(tex, max(start, 0)):
        env = _OPEN[m.group(1)]
        if env.endswith("*"):
            continue
        line = tex.count("\n", 0, m.start()) + 1
        rows = m.group(2).split(r"\\") if env == "eqnarray" else [m.group(2)]
        pending: list[str] = []
        for row in rows:
            pending += _LABEL.findall(row)
            if r"\nonumber" in row:
                continue
            out.append(Equation(len(out) + 1, tuple(pending), line, _snippet(row)))
            pending = []
        if pending:
            raise ValueError(f"line {line}: labels {pending} on unnumbered rows at the end of an eqnarray")
    return out


@lru_cache(maxsize=1)
def table() -> dict[str, int]:
    """The stored table: label -> published equation number (from ``equations.toml``)."""
    data = tomllib.loads((resources.files("grainstress.paper") / TABLE).read_text())
    return {label: int(n) for label, n in data["label"].items()}


def number(label: str) -> int:
    """The published number of the equation labelled ``label`` in the LaTeX source."""
    try:
        return table()[label]
    except KeyError:
        raise KeyError(f"equation label: {label!r} is not a label of the paper's equations "
                       f"(see grainstress/paper/EQUATIONS.md)") from None


def cite(*labels: str) -> str:
    """``eq. (N) [label]`` (or ``eqs. (N), (M) [a, b]``): the published number beside the label."""
    nums = ", ".join(f"({number(label)})" for label in labels)
    return f"{'eqs.' if len(labels) > 1 else 'eq.'} {nums} [{', '.join(labels)}]"


def _toml(eqs: list[Equation], source: str) -> str:
    lines = ["# LaTeX label -> equation number of Claudin, Bouchaud, Cates & Wittmer, Phys. Rev. E 57, 4441",
             f"# (1998), derived from {source} by `python -m grainstress.paper.equations` (do not edit).",
             f"equations = {len(eqs)}", "", "[label]"]
    lines += [f'"{label}" = {e.number}' for e in eqs for label in e.labels]
    return "\n".join(lines) + "\n"


def _markdown(eqs: list[Equation], source: str) -> str:
    lines = ["# The paper's equations: LaTeX labels and published numbers", "",
             "Claudin, Bouchaud, Cates & Wittmer, *Models of stress fluctuations in granular media*, "
             "Phys. Rev. E **57**, 4441 (1998), doi [10.1103/PhysRevE.57.4441]"
             "(https://doi.org/10.1103/PhysRevE.57.4441).  grainstress cites equations by the labels of "
             "the paper's LaTeX source; this table gives the number each has in the paper "
             "(`grainstress.paper.equations.cite(label)` writes both, e.g. `eq. (3) [exptail]`).", "",
             f"Derived from `{source}` by `python -m grainstress.paper.equations` (LaTeX's numbering: "
             "every `equation` and every `eqnarray` row without `\\nonumber`, in order; no appendix).  "
             "Equations without a label have a number but no name in the code.", "",
             "| eq. | label(s) | source line | LaTeX (start) |", "| ---: | --- | ---: | --- |"]
    for e in eqs:
        names = ", ".join(f"`{label}`" for label in e.labels) or "–"
        latex = e.latex.replace("|", r"\|").replace("`", "'")
        lines.append(f"| ({e.number}) | {names} | {e.line} | `{latex}` |" if latex else
                     f"| ({e.number}) | {names} | {e.line} | |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Derive the table from the .tex and write ``equations.toml`` and ``EQUATIONS.md`` beside this module."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m grainstress.paper.equations PAPER.tex", file=sys.stderr)
        return 2
    tex = Path(argv[0])
    eqs = derive(tex.read_text())
    here = Path(__file__).parent
    (here / TABLE).write_text(_toml(eqs, tex.name))
    (here / "EQUATIONS.md").write_text(_markdown(eqs, tex.name))
    print(f"{len(eqs)} equations, {sum(len(e.labels) for e in eqs)} labels -> {here / TABLE}, EQUATIONS.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
