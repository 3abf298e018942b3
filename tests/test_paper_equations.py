"""The table label -> published equation number (grainstress/paper/equations.toml) is the one the
paper's LaTeX source gives, and a few numbers are the equations they should be.  Exact: numbering
is counting."""
from __future__ import annotations

from pathlib import Path

import pytest

from grainstress.paper import equations

PAPER = "claudin-bouchaud-cates-wittmer-1998.tex"
# the source lies in shared/paper/, beside the checkout (CI: beside the fresh clone)
TEX = Path(__file__).resolve().parents[2] / "shared" / "paper" / PAPER
needs_tex = pytest.mark.skipif(not TEX.is_file(), reason=f"the paper's source {TEX} is not beside the checkout")


@needs_tex
def test_stored_table_is_the_one_derived_from_the_tex():
    derived = {label: e.number for e in equations.derive(TEX.read_text()) for label in e.labels}
    assert derived == equations.table()


@needs_tex
@pytest.mark.parametrize("label, number, fragment", [
    ("liudiscret", 1, r"w(i,j) = w_g + q_+(i-1,j-1)"),     # the first numbered display
    ("exptail", 3, r"\frac{w}{W^2}"),
    ("liudiff", 5, r"\partial_t w + \partial_x (vw)"),    # the unlabelled tail law before it is (4)
    ("Q1", 12, r"\sum_{\mbox{paths }"),
    ("CFC", 21, r"B(x \gg a,t)"),                          # its first row has \nonumber
    ("epe", 34, r"\partial_t w"),
    ("eps", 35, r"{\rho_0(ct-x) \over c-V_0}"),           # label on the unnumbered first row
    ("wemicro2", 37, r"\frac{1}{2 \tan \psi}"),
    ("C2vect", 65, r"\sigma^2 {c_0^4 \over c_R^2}"),
    ("his4", 79, ""),                                     # the last equation
])
def test_numbers_point_at_the_right_equations(label, number, fragment):
    eqs = equations.derive(TEX.read_text())
    assert equations.number(label) == number
    eq = eqs[number - 1]
    assert label in eq.labels
    assert fragment in eq.latex, eq.latex          # the start of its LaTeX (70 characters)
    assert len(eqs) == 79


def test_derivation_follows_latex_numbering_rules():
    tex = "\n".join([
        r"\newcommand{\be}{\begin{equation}}",        # before \begin{document}: not an equation
        r"\begin{document}",
        r"\be x = 1 \label{a} \ee",
        r"\beet y = 2 \eeet",                          # starred: no number
        r"% \be z = 3 \label{commented} \ee",
        r"\bea p & = & q \label{b} \\ r & = & s \nonumber \\ \label{c} u & = & v \eea",
        r"\bea \label{d} m & = & n \nonumber \\ o & = & p \eea",   # label on the \nonumber row
        r"\begin{equation} \label{e} \label{e2} k = 1 \end{equation}",
    ])
    got = [(e.number, e.labels) for e in equations.derive(tex)]
    assert got == [(1, ("a",)), (2, ("b",)), (3, ("c",)), (4, ("d",)), (5, ("e", "e2"))]


def test_cite_writes_number_and_label_and_names_an_unknown_label():
    assert equations.cite("Q2") == f"eq. ({equations.number('Q2')}) [Q2]"
    with pytest.raises(KeyError, match="'nolabel' is not a label"):
        equations.cite("nolabel")
