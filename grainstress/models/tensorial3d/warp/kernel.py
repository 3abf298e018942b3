"""The 2+1-D tensorial model on NVIDIA Warp, host side: ``T3Kernel(plan, device="cpu" | "cuda")``.

Same contract as the NumPy reference (:class:`grainstress.models.tensorial3d.numpy.T3Kernel`):
``run_batch(r0, r1)`` returns a ``BatchResult`` whose granule summaries have its keys, shapes and
meaning.  Per row: one ``step`` launch (:mod:`.kernels`); the observables of every row (the
profile of (F_t, F_x, F_y), and with a response Σ g_t·(x, y, |r|²)) are reduced on the device per
realisation, line by line then over the lines, into per-row buffers read back once per batch;
the histogram's counts are integer atomics on the device (its moments come from the profile's
reductions); the correlation and the response's G(x, y), radial averages and samples read the
layers of their few depths back to the host, where the reference's own code
(:meth:`grainstress.models.tensorial3d.numpy_observe.Tensor3Observers.at_depth`) turns them into
summaries.  ``rng_calls`` counts Philox evaluations (one per K grains of every drawn layer).
"""
from __future__ import annotations

import os

import numpy as np
import warp as wp

from grainstress.backends.contract import BatchResult
from grainstress.backends.warp.launch import inputs
from grainstress.models.tensorial3d.numpy_observe import Tensor3Observers, row_granules
from grainstress.models.tensorial3d.plan import T3Plan
from grainstress.models.tensorial3d.warp.kernels import build
from grainstress.models.tensorial3d.warp.spec import make_params, make_spec

DEVICES = ("cpu", "cuda")


class T3Kernel:
    """Warp kernel of the 2+1-D tensorial model, specialised on a :class:`T3Plan` (compiled once per spec)."""

    backend = "warp"

    def __init__(self, plan: T3Plan, device: str = "cpu"):
        if device not in DEVICES:
            raise ValueError(f"run.device: the warp backend runs on 'cpu' or 'cuda', got {device!r}")
        if not os.environ.get("GRAINSTRESS_WARP_VERBOSE"):
            wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)
        wp.init()
        if device == "cuda" and not wp.is_cuda_available():
            raise RuntimeError("run.device = 'cuda' but Warp finds no CUDA device")
        self.plan, self.device = plan, device
        self.wp_device = wp.get_device("cuda" if device == "cuda" else "cpu")
        self.backend_version = wp.config.version
        self.spec = make_spec(plan)
        self.k = build(self.spec)
        self.prm = make_params(plan)
        self.rng_calls = 0
        free = getattr(self.wp_device, "free_memory", 8 << 30) if device == "cuda" else 0
        self.batch_budget_bytes = int(min(4 << 30, 0.4 * free)) if device == "cuda" else 128 << 20
        self._bufs = None

    # -- buffers ----------------------------------------------------------------
    def _buffers(self, B: int) -> dict:
        if self._bufs is not None and self._bufs["B"] == B:
            return self._bufs
        p, s, dev = self.plan, self.spec, self.wp_device
        real = wp.float32 if p.precision.single else wp.float64
        W, H = p.width, p.height
        z = lambda shape, dt=wp.float64: wp.zeros(shape, dtype=dt, device=dev)   # noqa: E731
        gshape = (3, B, W, W) if p.response else (3, 1, 1, 1)
        b = {"B": B, "f": [z((s.components, B, W, W), real), z((s.components, B, W, W), real)],
             "g": [z(gshape, real), z(gshape, real)], "lines": z((3, B, W)), "mean": z((3, B)),
             "scratch": z((3, B)), "lmean": z((H, B, 3)), "lm2": z((H, B, 3)),
             "resp": z((H, B, 3) if p.response else (1, 1, 3)),
             "counts": z((max(1, len(p.hist_depths)), B, p.hist_bins + 2), wp.int32)}
        one = z((1, 1))
        if p.response:
            X, Y, R2 = Tensor3Observers(p, 0, 1).geometry()[:3]
            b["geom"] = {n: wp.array(np.ascontiguousarray(a), dtype=wp.float64, device=dev)
                         for n, a in (("X", X), ("Y", Y), ("R2", R2))}
        else:
            b["geom"] = {"X": one, "Y": one, "R2": one}
        self._bufs = b
        return b

    # -- one batch ----------------------------------------------------------------
    def _reduce(self, b: dict, t: int, f, g):
        """The per-row reductions of row t: moments of the loaded layer, the histogram, the response's sums."""
        p, k, B, W, dev = self.plan, self.k, b["B"], self.plan.width, self.wp_device
        d = t + 1
        geom = b["geom"]                    # X, Y, R2 (unread by modes 0 and 1)
        lines = lambda f, mode: inputs(k.lines, f=f, mode=mode, mean=b["mean"], **geom, out=b["lines"])  # noqa: E731
        fold = lambda count, out, mean: inputs(k.fold, lin=b["lines"], count=count, row=t, out=out,  # noqa: E731
                                               mean=mean)
        if p.profile or d in p.hist_depths:
            wp.launch(k.lines, dim=(B, W), inputs=lines(f, 0), device=dev)
            wp.launch(k.fold, dim=(3, B), inputs=fold(float(W * W), b["lmean"], b["mean"]), device=dev)
            wp.launch(k.lines, dim=(B, W), inputs=lines(f, 1), device=dev)
            wp.launch(k.fold, dim=(3, B), inputs=fold(1.0, b["lm2"], b["scratch"]), device=dev)
        if d in p.hist_depths:
            wp.launch(k.hist, dim=(B, W), device=dev,
                      inputs=inputs(k.hist, f=f, nominal=float(p.nominal_means[t]), bpu=p.hist_bins / p.hist_umax,
                                    bins=p.hist_bins, hd=p.hist_depths.index(d), counts=b["counts"]))
        if p.response:
            wp.launch(k.lines, dim=(B, W), inputs=lines(g, 2), device=dev)
            wp.launch(k.fold, dim=(3, B), inputs=fold(1.0, b["resp"], b["scratch"]), device=dev)

    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, k, s = self.plan, self.k, self.spec
        B, W, H, dev = r1 - r0, p.width, p.height, self.wp_device
        b = self._buffers(B)
        b["counts"].zero_()
        obs = Tensor3Observers(p, r0, r1)
        grid = (B, W, s.blocks)
        calls = B * W * s.blocks
        wp.launch(k.top, dim=grid, device=dev,
                  inputs=inputs(k.top, f=b["f"][0], g=b["g"][0], r0=r0, drawn=int(H > 1), prm=self.prm))
        self.rng_calls += calls * ((p.overload.random) + (bool(s.random) and H > 1))
        cur = 0
        for t in range(H):
            f, g = b["f"][cur], b["g"][cur]
            self._reduce(b, t, f, g)
            d = t + 1
            if d in p.corr_depths or (p.response and d in p.response_depths):
                ft = f[0].numpy() if d in p.corr_depths else None
                gh = g.numpy()[:3] if p.response and d in p.response_depths else None
                obs.at_depth(t, ft, gh)
            if t == H - 1:
                break
            drawn = int(bool(s.random) and t + 1 <= H - 2)
            wp.launch(k.step, dim=grid, device=dev,
                      inputs=inputs(k.step, fs=f, fd=b["f"][1 - cur], gs=g, gd=b["g"][1 - cur], t=t, r0=r0,
                                    drawn=drawn, prm=self.prm))
            self.rng_calls += calls * drawn
            cur = 1 - cur
        lmean, lm2 = b["lmean"].numpy(), b["lm2"].numpy()
        resp = b["resp"].numpy() if p.response else None
        counts = b["counts"].numpy().astype(np.int64)[: len(p.hist_depths)]
        granules = row_granules(p, obs, B, lmean, lm2, resp, counts)
        return BatchResult(r0, r1, granules, obs.samples)
