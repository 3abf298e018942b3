"""The fractions q_0..q_{N-2} of a whole row or layer of grains on NumPy, per q family.

Shared by the 2D q-model (``models/q/numpy.py``) and the 2+1-D one (``models/q3d/numpy.py``):
the arrays may have any shape ((batch, width) rows or (batch, width, width) layers), one value per
grain.  Draw d of the family is ``uniform(d)`` (the caller keys Philox: a row's or a layer's
counters); the last leg is not here, it takes the remainder (:func:`split`).  The formulae are
:mod:`grainstress.formulae.qsplit` bound to NumPy (``F``), every sum in increasing k, as the
compiled backends do grain by grain.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from grainstress.models.qfamily.plan import QFamily


def fractions(fam: QFamily, F, real, uniform: Callable[[int], np.ndarray], d0: int = 0) -> list:
    """q_0..q_{N-2} (each an array, or a scalar for ``fixed``) of family ``fam``.

    ``F``: the qsplit formulae bound to NumPy in the state precision; ``real``: its scalar type;
    ``uniform(d)``: the uniforms of draw d (d0 <= d < d0 + fam.draws, requested in increasing d).
    """
    N = fam.legs
    u = [uniform(d0 + d) for d in range(fam.draws)] if fam.name != "arching" else None
    # the bounded family's mix λ·s + (1-λ)/N of a flat simplex point s (λ = 1, no floor otherwise)
    lam = real(fam.lam if fam.name == "bounded" else 1.0)
    base = real(fam.base_fraction if fam.name == "bounded" else 0.0)
    if fam.name == "fixed":
        return [real(1.0 / N)] * (N - 1)
    if fam.name in ("uniform", "bounded"):
        if N == 2:
            q = [F.uniform2_fraction(u[0])]
            if fam.name == "bounded":
                q = [F.leg_fraction(q[0], real(1.0), lam, base)]
            return q
        if fam.spacings:
            # the gaps of the N - 1 sorted uniforms (a sort only reorders: the same values as the
            # compiled backends' compare-exchange networks), the last leg the remainder
            srt = np.sort(np.stack(u), axis=0)
            e = [srt[0]] + [F.spacing(srt[k], srt[k - 1]) for k in range(1, N - 1)]
            return [F.leg_fraction(x, real(1.0), lam, base) for x in e]
        e = [F.leg_weight_uniform(x) for x in u]
    elif fam.name == "power":
        le = [F.leg_log_weight_power(x, real(fam.inv_gamma)) for x in u]
        top = le[0]
        for x in le[1:]:
            top = np.maximum(top, x)
        e = [F.leg_weight_shifted(x, top) for x in le]
    elif fam.name == "binary":
        leg = F.binary_leg(u[0], N)
        return [F.binary_fraction(k, leg) for k in range(N - 1)]
    elif fam.name == "arching":
        a = F.arches(uniform(d0), real(fam.p_arch))
        leg = F.binary_leg(uniform(d0 + 1), N)
        qb = fractions(fam.base, F, real, uniform, d0 + 2)
        return [np.where(a, F.binary_fraction(k, leg), qb[k]) for k in range(N - 1)]
    else:  # pragma: no cover - validated by the scene
        raise ValueError(fam.name)
    s = e[0]
    for x in e[1:]:
        s = s + x
    inv = real(1.0) / s
    return [F.leg_fraction(e[k], inv, lam, base) for k in range(N - 1)]


def split(F, q: list, w: np.ndarray) -> list:
    """Amounts T_0..T_{N-1} sent down each leg; Σ_k T_k = w to one rounding (the last leg takes
    the remainder, :func:`grainstress.formulae.qsplit.last_leg_amount`)."""
    T = [F.leg_amount(qk, w) for qk in q]
    emitted = T[0]
    for x in T[1:]:
        emitted = emitted + x
    T.append(F.last_leg_amount(w, emitted))
    return T
