"""Composite Gauss-Legendre quadrature (private helper).

Panels of ``order`` points; for an integrand resolved by the panels the error
is spectrally small, so quadrature errors in this package are at rounding
level (~1e-13 relative) unless stated otherwise.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=8)
def _ref(order, lobatto=False):
    if not lobatto:
        return np.polynomial.legendre.leggauss(order)
    P = np.polynomial.legendre.Legendre.basis(order - 1)
    x = np.concatenate(([-1.0], np.sort(P.deriv().roots().real), [1.0]))
    return x, 2.0 / (order * (order - 1) * P(x) ** 2)


def gauss_legendre(a, b, n, order=20, lobatto=False):
    """Nodes and weights (both ``(m,)``, m >= n) for ``int_a^b f``.

    ``lobatto=True``: Gauss-Lobatto panels, whose nodes include both ends
    (and shared panel ends appear twice, with their weights split)."""
    n_pan = max(1, -(-int(n) // order))
    x0, w0 = _ref(order, lobatto)
    edges = np.linspace(a, b, n_pan + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    x = (mid[:, None] + half[:, None] * x0[None, :]).ravel()
    w = (half[:, None] * w0[None, :]).ravel()
    return x, w
