"""Weight conservation on 2+1-D lattices: every row of a periodic layer carries exactly the weight above it.

Each grain sends q_k·w down its first N-1 legs and the remainder down the last
(:func:`grainstress.formulae.qsplit.last_leg_amount`), so a row's total weight is the row above's plus
W²·w_g up to rounding.  Rounding bound per row: a child sums N + 1 terms and its parents' splits
round once more each, so the layer total drifts by at most (N + 2)·ε·(its weight) per row: after H
rows the mean over a granule is d·w_g + B0 within (N + 2)·ε·H relative (ε of the precision; the
float64 averages over the granule add ~W²·2^-53, far below).  Checked on every granule, with and
without a uniform overload, on both lattices and both precisions.  The response channel (a unit
source, no body force) keeps its unit mass on every row to the same bound.
"""
import numpy as np
import pytest

from grainstress.models.registry import make_kernel
from tests.models.q3d.helpers import scene

EPS = {"float32": float(np.finfo(np.float32).eps), "float64": float(np.finfo(np.float64).eps)}


@pytest.mark.parametrize("lattice,N", [("square", 4), ("triangular", 3)])
@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("B0", [0.0, 2.5])
def test_every_row_carries_the_weight_above(lattice, N, precision, B0):
    H = 24
    ov = {"kind": "uniform", "B0": B0} if B0 else None
    s = scene(width=6, height=H, lattice=lattice, precision=precision, realisations=64, overload=ov,
              depths=[H], corr=False, hist=False)
    res = make_kernel(s).run_batch(0, 64)
    tol = (N + 2) * EPS[precision] * H
    expect = np.arange(1, H + 1) * 1.0 + B0
    for g in res.granules:
        np.testing.assert_allclose(g["profile"].mean, expect, rtol=tol, atol=0.0)
        # the response's unit mass: Σ_sites <g> over the granule's realisations at the response depth
        np.testing.assert_allclose(g["response_xy"].mean.sum(axis=(1, 2)), 1.0, rtol=tol, atol=0.0)
