"""The q-model row step on the NumPy reference backend.

Vectorised over (batch, width); rows are a Python loop.  This is the
yardstick: every other backend is compared against it observable by
observable.  Summation order inside a child: w_g first, then the legs in
increasing k (see :func:`emit`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from grainstress.formulae import lattice, pile, qsplit
from grainstress.formulae.bind import bind_modules
from grainstress.models.q.plan import STREAM_Q, QFamily, QPlan
from grainstress.models.qfamily.numpy import fractions as family_fractions, split as family_split
from grainstress.backends.contract import BatchResult
from grainstress.backends.numpy.base import ReferenceKernel
from grainstress.backends.numpy.observe import RowObservers
from grainstress.backends.numpy.prims import namespace

_F = {p: bind_modules([qsplit, pile], {**namespace(p), "absolute": np.abs}) for p in ("float32", "float64")}
_G = _F["float64"]   # the pile geometry is float64 on every precision (formulae/pile.py)


class QKernel(ReferenceKernel):
    """NumPy q-model kernel specialised on a :class:`QPlan`."""

    def __init__(self, plan: QPlan):
        super().__init__(plan)
        self.F = _F[plan.precision]

    # -- the top row ----------------------------------------------------------
    def top(self, rs: np.ndarray):
        """Row 0 (depth 1): w = w_g + overload; g = δ(i - source). Shapes (B, W)."""
        w = self.loaded_top(rs, self.body(0))
        return w, (self.unit_source(len(rs)) if self.plan.response else None)

    def x_phys(self, t: int) -> np.ndarray:
        """x of every column of row t relative to the pile (or bias) axis, in columns."""
        p = self.plan
        return _G.pile_x(np.arange(p.width), lattice.row_shift(p.legs, t), p.pile_center)

    def body(self, t: int) -> np.ndarray:
        """Grain weight of every column of row t: w_g, or w_g inside the pile and 0 outside."""
        p, real = self.plan, self.real
        if not p.pile_c:
            return np.full(p.width, p.grain_weight, dtype=real)
        inside = _G.inside_pile(self.x_phys(t), p.pile_c, t, p.pile_cap)
        return self.F.pile_body(inside, real(p.grain_weight))

    # -- fractions q_k of every grain of a row --------------------------------
    def fractions(self, rs: np.ndarray, t: int) -> list:
        """q_0..q_{N-2} for the grains of row t (the last leg takes the remainder)."""
        if self.plan.bias_v0:
            return self._biased(rs, t)
        return self._fractions(self.plan.family, rs, t, 0)

    def _biased(self, rs, t):
        """Edwards' model (eq. ``epe``): q_0 = (1 - v)/2, v = V0 sign(x) + noise (2u - 1)."""
        p, real, F = self.plan, self.real, self.F
        v = F.bias_drift(real(p.bias_v0), _G.sign(self.x_phys(t)).astype(real)[None, :])
        if p.bias_noise:
            u = self._uniforms(rs, t, 0, STREAM_Q)
            v = F.bias_noisy(v, real(p.bias_noise), u)
        return [F.bias_fraction(v) * np.ones((len(rs), 1), dtype=real)]

    def _fractions(self, fam: QFamily, rs, t, d0):
        return family_fractions(fam, self.F, self.real, lambda d: self._uniforms(rs, t, d, STREAM_Q), d0)

    def split(self, q: list, w: np.ndarray) -> list:
        """Amounts T_0..T_{N-1} sent down each leg; Σ_k T_k = w to one rounding."""
        return family_split(self.F, q, w)

    # -- emission to the next row ---------------------------------------------
    def emit(self, T: list, t: int, body):
        """Row t+1 from the amounts T of row t's parents; ``body`` is row t+1's own weight.

        Returns (new row, outflow (B, 2) to the left/right sides or None).
        Reflecting walls put what would leave back into the edge column.
        """
        p, real = self.plan, self.real
        B, W = T[0].shape
        new = np.broadcast_to(np.asarray(body, dtype=real), (B, W)).copy()
        lost = np.zeros((B, 2)) if not p.periodic else None
        reflect = p.boundary == "reflecting"
        for k, Tk in enumerate(T):
            off = lattice.leg_offset(k, p.legs, t)
            if p.periodic:
                new += np.roll(Tk, off, axis=1)
            elif off > 0:
                new[:, off:] += Tk[:, :W - off]
                if reflect:
                    new[:, W - 1] = self.F.reflected(new[:, W - 1], Tk[:, W - off:].sum(axis=1))
                else:
                    lost[:, 1] += Tk[:, W - off:].sum(axis=1, dtype=np.float64)
            elif off < 0:
                new[:, :off] += Tk[:, -off:]
                if reflect:
                    new[:, 0] = self.F.reflected(new[:, 0], Tk[:, :-off].sum(axis=1))
                else:
                    lost[:, 0] += Tk[:, :-off].sum(axis=1, dtype=np.float64)
            else:
                new += Tk
        return new, lost

    # -- one batch ------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p = self.plan
        rs = np.arange(r0, r1, dtype=np.int64)
        calls0 = self.rng_calls
        obs = RowObservers(p, r0, r1)
        w, g = self.top(rs)
        for t in range(p.height):
            obs.row(t, w, g)
            if t == p.height - 1:
                break
            q = self.fractions(rs, t)
            T = self.split(q, w)
            w, lost = self.emit(T, t, self.body(t + 1))
            obs.outflow(t, lost)
            if g is not None:
                g, _ = self.emit(self.split(q, g), t, 0.0)
        res = BatchResult(r0, r1, obs.granules(), obs.samples, obs.fields)
        res.rng_calls = self.rng_calls - calls0
        return res
