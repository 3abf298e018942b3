"""The 2+1-D tensorial model on Taichi, host side: ``T3Kernel(plan, device="cpu" | "cuda")``.

The schedule of the Warp host (:mod:`grainstress.models.tensorial3d.warp.kernel`), with the kernels of
:mod:`.kernels`: one ``step`` launch per row, the observables of every row reduced per realisation on
the device, the histogram's counts by integer atomics, and the layers of the correlation and response
depths read back to the reference's own observers
(:meth:`grainstress.models.tensorial3d.numpy_observe.Tensor3Observers.at_depth`).  ``rng_calls``
counts Philox evaluations (one per K grains of every drawn layer).
"""
from __future__ import annotations

import numpy as np

from grainstress.backends.taichi import runtime  # first: it keeps Taichi's import banner off
import taichi as ti  # noqa: E402

from grainstress.backends.contract import BatchResult
from grainstress.backends.taichi.prims import real_type
from grainstress.models.tensorial3d.numpy_observe import Tensor3Observers, row_granules
from grainstress.models.tensorial3d.plan import T3Plan
from grainstress.models.tensorial3d.spec import make_spec
from grainstress.models.tensorial3d.taichi.kernels import build


class T3Kernel:
    """Taichi kernel of the 2+1-D tensorial model, specialised on a :class:`T3Plan`, on 'cpu' or 'cuda'."""

    backend = "taichi"

    def __init__(self, plan: T3Plan, device: str = "cpu"):
        self.device = runtime.ensure(device)
        self.backend_version = runtime.version()
        self.plan = plan
        self.spec = make_spec(plan)
        self.k = build(self.spec)
        self.rng_calls = 0
        self.batch_budget_bytes = (2 << 30) if self.device == "cuda" else 128 << 20
        real = np.float32 if plan.precision.single else np.float64
        p = plan
        self.c = ti.Vector([real(1.0 / p.star.n), real(2.0 * p.r), real(p.tan_psi), real(2.0 * p.spread_h)],
                           dt=real_type(p.precision))
        self.num = dict(dt0=real(p.spread_t), tre0=real(2.0 * p.r * p.c0sq), p_max=real(p.p_value),
                        c0sq=real(p.c0sq), eta_amp=real(p.eta_amp))
        self._bufs = None

    def _buffers(self, B: int) -> dict:
        if self._bufs is not None and self._bufs["B"] == B:
            return self._bufs
        p, s = self.plan, self.spec
        real = real_type(p.precision)
        W, H = p.width, p.height
        z = lambda shape, dt=ti.f64: ti.ndarray(dtype=dt, shape=shape)   # noqa: E731
        gshape = (3, B, W, W) if p.response else (3, 1, 1, 1)
        b = {"B": B, "f": [z((s.components, B, W, W), real), z((s.components, B, W, W), real)],
             "g": [z(gshape, real), z(gshape, real)], "lines": z((3, B, W)), "mean": z((3, B)),
             "scratch": z((3, B)), "lmean": z((H, B, 3)), "lm2": z((H, B, 3)),
             "resp": z((H, B, 3) if p.response else (1, 1, 3)),
             "counts": z((max(1, len(p.hist_depths)), B, p.hist_bins + 2), ti.i32)}
        if p.response:
            geom = Tensor3Observers(p, 0, 1).geometry()[:3]
            b["geom"] = {}
            for name, a in zip(("X", "Y", "R2"), geom):
                arr = z((W, W))
                arr.from_numpy(np.ascontiguousarray(a))
                b["geom"][name] = arr
        else:
            one = z((1, 1))
            b["geom"] = {"X": one, "Y": one, "R2": one}
        self._bufs = b
        return b

    def _reduce(self, b: dict, t: int, f, g):
        """The per-row reductions of row t (as the Warp host's ``_reduce``)."""
        p, k, B, W = self.plan, self.k, b["B"], self.plan.width
        d = t + 1
        geom = b["geom"]                    # X, Y, R2 (unread by modes 0 and 1)
        if p.profile or d in p.hist_depths:
            k.lines(f=f, B=B, mode=0, mean=b["mean"], **geom, out=b["lines"])
            k.fold(lin=b["lines"], B=B, count=float(W * W), row=t, out=b["lmean"], mean=b["mean"])
            k.lines(f=f, B=B, mode=1, mean=b["mean"], **geom, out=b["lines"])
            k.fold(lin=b["lines"], B=B, count=1.0, row=t, out=b["lm2"], mean=b["scratch"])
        if d in p.hist_depths:
            k.hist(f=f, B=B, nominal=float(p.nominal_means[t]), bpu=p.hist_bins / p.hist_umax, bins=p.hist_bins,
                   hd=p.hist_depths.index(d), counts=b["counts"])
        if p.response:
            k.lines(f=g, B=B, mode=2, mean=b["mean"], **geom, out=b["lines"])
            k.fold(lin=b["lines"], B=B, count=1.0, row=t, out=b["resp"], mean=b["scratch"])

    def _read(self, b: dict, f, n: int) -> np.ndarray:
        """The first n components of layer ``f`` on the host, (n, B, W, W) (one copy of what is read)."""
        if "read" not in b:
            b["read"] = ti.ndarray(dtype=real_type(self.plan.precision), shape=(3, b["B"], self.plan.width,
                                                                               self.plan.width))
        self.k.take(f, b["B"], n, b["read"])
        return b["read"].to_numpy()[:n]

    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, k, s, n = self.plan, self.k, self.spec, self.num
        B, W, H = r1 - r0, p.width, p.height
        b = self._buffers(B)
        b["counts"].fill(0)
        obs = Tensor3Observers(p, r0, r1)
        calls = B * W * s.blocks
        ov = p.overload
        real = np.float32 if p.precision.single else np.float64
        k.top(f=b["f"][0], g=b["g"][0], B=B, r0=r0, drawn=int(H > 1), seed=p.seed, wg=real(p.grain_weight),
              ov_add=real(ov.added), ov_amp=real(ov.amplitude), c=self.c, p_max=n["p_max"], c0sq=n["c0sq"],
              eta_amp=n["eta_amp"], src_i=p.response_source, src_j=p.response_source_y)
        self.rng_calls += calls * ((ov.random) + (bool(s.random) and H > 1))
        cur = 0
        for t in range(H):
            f, g = b["f"][cur], b["g"][cur]
            self._reduce(b, t, f, g)
            d = t + 1
            if d in p.corr_depths or (p.response and d in p.response_depths):
                ft = self._read(b, f, 1)[0] if d in p.corr_depths else None
                gh = self._read(b, g, 3) if p.response and d in p.response_depths else None
                obs.at_depth(t, ft, gh)
            if t == H - 1:
                break
            drawn = int(bool(s.random) and t + 1 <= H - 2)
            k.step(fs=f, fd=b["f"][1 - cur], gs=g, gd=b["g"][1 - cur], B=B, t=t, r0=r0, drawn=drawn, seed=p.seed,
                   wg=real(p.grain_weight), c=self.c, dt0=n["dt0"], tre0=n["tre0"], p_max=n["p_max"], c0sq=n["c0sq"],
                   eta_amp=n["eta_amp"])
            self.rng_calls += calls * drawn
            cur = 1 - cur
        lmean, lm2 = b["lmean"].to_numpy(), b["lm2"].to_numpy()
        resp = b["resp"].to_numpy() if p.response else None
        counts = b["counts"].to_numpy().astype(np.int64)[: len(p.hist_depths)]
        return BatchResult(r0, r1, row_granules(p, obs, B, lmean, lm2, resp, counts), obs.samples)
