"""The 2+1-D q-model on the NumPy reference backend: the yardstick of the compiled kernels.

Vectorised over (batch, W, W) layers; rows are a Python loop.  Each row t: the q's of every
grain (:func:`grainstress.models.qfamily.numpy.fractions`, draws keyed by
:func:`grainstress.backends.numpy.rng.layer_uniforms`), the amounts T_k = q_k·w (the last leg
takes the remainder), and row t+1 = w_g + Σ_k T_k shifted by leg k's offset
(:mod:`grainstress.formulae.lattice3d`), the legs added in increasing k.  Weight leaving an open
side is lost.  Observers: :class:`grainstress.backends.numpy.observe_layers.LayerObservers`.
"""
from __future__ import annotations

import numpy as np

from grainstress.backends.contract import BatchResult
from grainstress.backends.numpy.base import ReferenceKernel
from grainstress.backends.numpy.observe_layers import LayerObservers
from grainstress.backends.numpy.prims import namespace
from grainstress.backends.numpy.rng import layer_uniforms
from grainstress.formulae import lattice3d, qsplit
from grainstress.formulae.bind import bind_modules
from grainstress.models.q3d.plan import STREAM_OVERLOAD, STREAM_Q, Q3Plan
from grainstress.models.qfamily.numpy import fractions, split

_F = {p: bind_modules([qsplit], namespace(p)) for p in ("float32", "float64")}
_L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})


def leg_offsets(plan: Q3Plan, t: int) -> list[tuple[int, int]]:
    """(dx_k, dy_k) of every leg k of the parents of row t."""
    code = lattice3d.LATTICE_CODES[plan.lattice]
    return [(int(_L.leg_offset_x(k, code, t)), int(_L.leg_offset_y(k, code, t))) for k in range(plan.legs)]


def shifted_add(new: np.ndarray, T: np.ndarray, dx: int, dy: int, periodic: bool) -> None:
    """new[:, j + dy, i + dx] += T[:, j, i] for every grain (wrapped periodic, dropped beyond open sides)."""
    if periodic:
        new += np.roll(T, (dy, dx), axis=(1, 2))
        return
    W = T.shape[1]
    dst = tuple(slice(max(0, d), W + min(0, d)) for d in (dy, dx))
    src = tuple(slice(max(0, -d), W - max(0, d)) for d in (dy, dx))
    new[(slice(None),) + dst] += T[(slice(None),) + src]


class Q3Kernel(ReferenceKernel):
    """NumPy 2+1-D q-model kernel specialised on a :class:`Q3Plan`."""

    def __init__(self, plan: Q3Plan):
        super().__init__(plan)
        self.F = _F[plan.precision]

    def layer_uniforms(self, rs: np.ndarray, t: int, d: int, stream: int) -> np.ndarray:
        """Draw d of every grain of row t, (B, W, W); one call per layer (``rng_calls`` counts them)."""
        self.rng_calls += 1
        p = self.plan
        return layer_uniforms(p.seed, rs, t, p.width, d, stream, p.precision, p.rng)

    def top(self, rs: np.ndarray):
        """Row 0 (depth 1): w = w_g + overload, g = δ at the source.  Shapes (B, W, W)."""
        p, real, W = self.plan, self.real, self.plan.width
        w = np.full((len(rs), W, W), p.grain_weight, dtype=real)
        ov = p.overload
        if ov.kind == "uniform":
            w += real(ov.added)
        elif ov.random:
            u = self.layer_uniforms(rs, 0, 0, STREAM_OVERLOAD)
            w += real(ov.added) + real(ov.amplitude) * (real(2.0) * u - real(1.0))
        g = None
        if p.response:
            g = np.zeros((len(rs), W, W), dtype=real)
            g[:, p.response_source_y, p.response_source] = real(1.0)
        return w, g

    def emit(self, T: list, t: int, body: float) -> np.ndarray:
        """Row t+1 from the amounts T_k (B, W, W) of row t's parents: body + Σ_k T_k shifted, in increasing k."""
        p, real = self.plan, self.real
        new = np.full(T[0].shape, body, dtype=real)
        for Tk, (dx, dy) in zip(T, leg_offsets(p, t)):
            shifted_add(new, Tk, dx, dy, p.periodic)
        return new

    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p = self.plan
        rs = np.arange(r0, r1, dtype=np.int64)
        calls0 = self.rng_calls
        obs = LayerObservers(p, r0, r1)
        w, g = self.top(rs)
        for t in range(p.height):
            obs.row(t, w, g)
            if t == p.height - 1:
                break
            q = fractions(p.family, self.F, self.real, lambda d: self.layer_uniforms(rs, t, d, STREAM_Q))
            w = self.emit(split(self.F, q, w), t, p.grain_weight)
            if g is not None:
                g = self.emit(split(self.F, q, g), t, 0.0)
        res = BatchResult(r0, r1, obs.granules(), obs.samples)
        res.rng_calls = self.rng_calls - calls0
        return res
