"""The 2+1-D tensorial row step on the NumPy reference backend: the yardstick of the compiled kernels.

Vectorised over (batch, W, W) layers; rows are a Python loop.  Each row t: the coefficients of
every parent (d_t from its p, or η from its noise; keyed by
:func:`grainstress.backends.numpy.rng.layer_uniforms`), the n inclined legs' (f_k, h_k·e_k) and
the vertical leg's remainder (:mod:`grainstress.models.tensorial3d.formulae.emission`), and row
t+1 = body + vertical leg + Σ_k leg k shifted by its axial offset, legs in increasing k.  Force
leaving an open side is lost.  Coefficients are computed once per grain and serve both channels.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from grainstress.backends.contract import NUMPY_BUDGET_BYTES, BatchResult
from grainstress.backends.numpy.base import ReferenceKernel
from grainstress.backends.numpy.prims import namespace
from grainstress.backends.numpy.rng import layer_uniforms
from grainstress.formulae.bind import bind_modules
from grainstress.models.tensorial3d.formulae import emission
from grainstress.models.tensorial3d.numpy_observe import Tensor3Observers
from grainstress.models.tensorial3d.plan import STREAM_ETA, STREAM_OVERLOAD, STREAM_P, T3Plan

_F = {p: bind_modules([emission], namespace(p)) for p in ("float32", "float64")}


def shifted_add(new: np.ndarray, T: np.ndarray, di: int, dj: int, periodic: bool) -> None:
    """new[:, j + dj, i + di] += T[:, j, i] for every grain (wrapped periodic, dropped beyond open sides)."""
    if periodic:
        new += np.roll(T, (dj, di), axis=(1, 2))
        return
    W = T.shape[1]
    dst = tuple(slice(max(0, d), W + min(0, d)) for d in (dj, di))
    src = tuple(slice(max(0, -d), W - max(0, d)) for d in (dj, di))
    new[(slice(None),) + dst] += T[(slice(None),) + src]


class T3Kernel(ReferenceKernel):
    """NumPy kernel of the 2+1-D tensorial model, specialised on a :class:`T3Plan`.

    State of one channel: ``(F_t, F_x, F_y)``, each (batch, W, W) in the plan's precision.
    """

    # three components and 2n leg arrays in flight per channel: a third of the scalar budget
    batch_budget_bytes = NUMPY_BUDGET_BYTES // 3

    def __init__(self, plan: T3Plan):
        super().__init__(plan)
        F, real = _F[plan.precision], self.real
        self.F = F
        self.k = SimpleNamespace(inv_n=real(1.0 / plan.star.n), two_r=real(2.0 * plan.r),
                                 tan_psi=real(plan.tan_psi), two_dh=real(2.0 * plan.spread_h),
                                 dt=real(plan.spread_t), two_r_eta=real(2.0 * plan.r * plan.c0sq))

    def layer_uniforms(self, rs: np.ndarray, t: int, stream: int) -> np.ndarray:
        """Draw 0 of every grain of row t on ``stream``, (B, W, W); one call per layer (``rng_calls``)."""
        self.rng_calls += 1
        p = self.plan
        return layer_uniforms(p.seed, rs, t, p.width, 0, stream, p.precision, p.rng)

    def top(self, rs: np.ndarray):
        """Row 0: F_t = w_g + overload, F_h = 0; the response g_t = δ at the source, g_h = 0.  (B, W, W) each."""
        p, real, W = self.plan, self.real, self.plan.width
        ft = np.full((len(rs), W, W), p.grain_weight, dtype=real)
        ov = p.overload
        if ov.kind == "uniform":
            ft += real(ov.added)
        elif ov.random:
            u = self.layer_uniforms(rs, 0, STREAM_OVERLOAD)
            ft += real(ov.added) + real(ov.amplitude) * (real(2.0) * u - real(1.0))
        zero = np.zeros_like(ft)
        g = None
        if p.response:
            gt = np.zeros_like(ft)
            gt[:, p.response_source_y, p.response_source] = real(1.0)
            g = (gt, zero.copy(), zero.copy())
        return (ft, zero, zero.copy()), g

    def coefficients(self, rs: np.ndarray, t: int) -> SimpleNamespace:
        """(dt, two_r_eta) of the parents of row t: constants, or (B, W, W) arrays where drawn per grain."""
        p, F, c = self.plan, self.F, self.k
        dt, two_r_eta = c.dt, c.two_r_eta
        if p.random_p:
            dt = F.three_leg_spread(F.p_uniform(self.layer_uniforms(rs, t, STREAM_P), self.real(p.p_value)))
        if p.random_eta:
            eta = F.eta_uniform(self.layer_uniforms(rs, t, STREAM_ETA), self.real(p.c0sq), self.real(p.eta_amp))
            two_r_eta = F.two_r_times(c.two_r, eta)
        return SimpleNamespace(dt=dt, two_r_eta=two_r_eta)

    def legs(self, state, coef):
        """The n inclined legs of every parent: [(f_k, hx_k or None, hy_k or None)] (the force
        components down leg k; None where e_k has no such component), in increasing k."""
        p, F, c = self.plan, self.F, self.k
        ft, fx, fy = state
        out = []
        for ex, ey in p.star.vectors:
            if ex and ey:
                eh = F.along(self.real(ex), fx, self.real(ey), fy)
            else:
                eh = F.along_axis(self.real(ex), fx) if ex else F.along_axis(self.real(ey), fy)
            f = F.leg_vertical(c.inv_n, coef.dt, ft, c.two_r, eh)
            h = (F.leg_parallel(c.tan_psi, f) if p.parallel
                 else F.leg_horizontal(c.inv_n, c.two_dh, eh, coef.two_r_eta, ft))
            out.append((f, self.real(ex) * h if ex else None, self.real(ey) * h if ey else None))
        return out

    def emit(self, state, coef, body: float):
        """Row t+1 of one channel from its parents' state and coefficients: (F_t, F_x, F_y)."""
        p, F = self.plan, self.F
        legs = self.legs(state, coef)
        new = []
        for comp, f in enumerate(state):
            parts = [leg[comp] for leg in legs]
            carried = None
            for part in parts:
                if part is not None:
                    carried = part if carried is None else carried + part
            child = F.rest(f, carried)
            if comp == 0:
                child = self.real(body) + child
            for part, (di, dj) in zip(parts, p.star.offsets):
                if part is not None:
                    shifted_add(child, part, di, dj, p.periodic)
            new.append(child.astype(self.real, copy=False))
        return tuple(new)

    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p = self.plan
        rs = np.arange(r0, r1, dtype=np.int64)
        calls0 = self.rng_calls
        obs = Tensor3Observers(p, r0, r1)
        f, g = self.top(rs)
        for t in range(p.height):
            obs.row_tensor(t, f, g)
            if t == p.height - 1:
                break
            coef = self.coefficients(rs, t)
            f = self.emit(f, coef, p.grain_weight)
            if g is not None:
                g = self.emit(g, coef, 0.0)
        res = BatchResult(r0, r1, obs.granules(), obs.samples)
        res.rng_calls = self.rng_calls - calls0
        return res
