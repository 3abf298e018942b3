"""The 2+1-D q-model on Taichi: ``Q3Kernel(plan, device="cpu" | "cuda")``.

Same contract as :class:`grainstress.models.q3d.numpy.Q3Kernel` (the reference): the same random
numbers (the layer keying, one Philox call per draw and block of K parents), the same arithmetic
in the same order, and granule summaries with the same keys (:mod:`.program` for the kernels).
The per-line partial sums come to the host, which sums them over lines in a fixed order and builds
the granule moments (:mod:`grainstress.observables.layer_summaries`); the response rows are
reduced there too.  Device memory per realisation: the state (2 layers per channel), the leg
amounts (N layers per channel), the response rows (8·W² per response depth) and the per-line sums.
"""
from __future__ import annotations

import numpy as np
import taichi as ti

from grainstress.backends.contract import BatchResult
from grainstress.backends.taichi import runtime
from grainstress.backends.taichi.host import BATCH_BUDGET_BYTES
from grainstress.backends.taichi.prims import real_type
from grainstress.formulae import lattice3d
from grainstress.formulae.bind import bind_modules
from grainstress.models.q3d.plan import Q3Plan
from grainstress.models.q3d.taichi.program import program
from grainstress.observables import radial
from grainstress.observables.granules import granule_moments, n_granules
from grainstress.observables.layer_summaries import lag_pairs, layer_granules

_L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})


class Q3Kernel:
    """Taichi 2+1-D q-model kernel specialised on a :class:`Q3Plan`, on ``device`` 'cpu' or 'cuda'."""

    backend = "taichi"

    def __init__(self, plan: Q3Plan, device: str = "cpu"):
        self.device = runtime.ensure(device)
        self.backend_version = runtime.version()
        self.plan = plan
        self.batch_budget_bytes = BATCH_BUDGET_BYTES[self.device]
        self.rng_calls = 0
        self.prog = program(plan)
        self.hist_rows = list(plan.hist_depths)
        self.resp_rows = list(plan.response_depths)
        self.corr_rows = list(plan.corr_depths)
        if self.corr_rows:
            di, dj, _ = radial.lag_vectors(plan.lattice, plan.corr_max_lag)
            self._lag = (ti.ndarray(ti.i32, len(di)), ti.ndarray(ti.i32, len(dj)), len(di))
            self._lag[0].from_numpy(di.astype(np.int32))
            self._lag[1].from_numpy(dj.astype(np.int32))
        self._bufs = None

    def _buffers(self, nb: int) -> dict:
        if self._bufs is not None and self._bufs["nb"] == nb:
            return self._bufs
        p = self.plan
        W, H, N, CH = p.width, p.height, p.legs, 2 if p.response else 1
        real = real_type(str(p.precision))
        nhd, nrd, ncd = max(1, len(self.hist_rows)), max(1, len(self.resp_rows)), len(self.corr_rows)
        b = {"nb": nb, "S": ti.ndarray(real, (nb, CH, 2, W, W)), "T": ti.ndarray(real, (nb, CH, N, W, W)),
             "PR": ti.ndarray(ti.f64, (nb, H, 4, W)), "PH": ti.ndarray(ti.f64, (nb, nhd, 2, W)),
             "HC": ti.ndarray(ti.i64, (n_granules(nb), nhd, p.hist_bins + 2)),
             "RS": ti.ndarray(ti.f64, (nb, nrd, W, W) if self.resp_rows else (1, 1, 1, 1))}
        if ncd:
            b["PC"] = ti.ndarray(ti.f64, (ncd, self._lag[2] + 1, nb, W))
        self._bufs = b
        return b

    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, prog = self.plan, self.prog
        nb, H = r1 - r0, p.height
        b = self._buffers(nb)
        b["HC"].fill(0)
        code = lattice3d.LATTICE_CODES[p.lattice]
        bpu = p.hist_bins / p.hist_umax if p.hist_bins else 0.0
        period = lattice3d.ROW_PERIOD[p.lattice]

        def observe(row: int, par: int):
            d = row + 1
            prog.observe(S=b["S"], PR=b["PR"], PH=b["PH"], HC=b["HC"], RS=b["RS"], nb=nb, par=par, t=row,
                         mu=p.nominal_means[row], s1=float(_L.layer_shift(code, row)),
                         hd=self.hist_rows.index(d) if d in self.hist_rows else -1,
                         rd=self.resp_rows.index(d) if d in self.resp_rows else -1, bpu=bpu)
            if d in self.corr_rows:
                di, dj, n = self._lag
                prog.lags(S=b["S"], PC=b["PC"], di=di, dj=dj, nb=nb, nlag=n, par=par, mu=p.nominal_means[row],
                          cd=self.corr_rows.index(d))

        prog.top(b["S"], nb, r0, p.seed)
        observe(0, 0)
        for t in range(H - 1):
            par = t % 2
            prog.emit(S=b["S"], T=b["T"], nb=nb, r0=r0, seed=p.seed, t=t, par=par)
            prog.gathers[t % period](b["S"], b["T"], nb, par)
            observe(t + 1, 1 - par)
        K = p.precision.columns_per_call
        calls = nb * p.width * (-(-p.width // K)) * (p.family.draws * (H - 1) + (1 if p.overload.random else 0))
        self.rng_calls += calls
        res = BatchResult(r0, r1, layer_granules(p, nb, **self._summaries(b, nb)), self._samples(b, r0, r1))
        res.rng_calls = calls
        return res

    def _summaries(self, b, nb: int) -> dict:
        p = self.plan
        PR = np.moveaxis(b["PR"].to_numpy().sum(axis=-1), 0, -1)        # (H, 4, B): lines summed in order
        kw = {}
        if p.profile:
            kw["profile"] = np.moveaxis(PR[:, 0:2], 1, 0)
        if p.response:
            kw["centroid"] = np.moveaxis(PR[:, 2:4], 1, 0)
        if self.hist_rows:
            kw["hist_sums"] = np.moveaxis(b["PH"].to_numpy().sum(axis=-1), 0, -1).swapaxes(0, 1)
            kw["hist_counts"] = b["HC"].to_numpy().astype(np.int64)
        if self.resp_rows:
            RS = b["RS"].to_numpy()
            order = [self.resp_rows.index(d) for d in p.response_depths]
            m = granule_moments(RS[:, order])
            kw["response"] = (m.mean, m.m2)
            src = (p.response_source, p.response_source_y)
            kw["response_radial"] = np.stack([
                radial.radial_mean(RS[:, self.resp_rows.index(d)],
                                   radial.response_bins(p.lattice, p.width, d - 1, src, p.periodic), p.response_radii)
                for d in p.response_depths]).transpose(0, 2, 1)
        if self.corr_rows:
            a = b["PC"].to_numpy().sum(axis=-1)                                # (ncd, lags + 1, B)
            a = a / np.concatenate([lag_pairs(p), [float(p.width * p.width)]])[None, :, None]
            kw["corr"] = a[[self.corr_rows.index(d) for d in p.corr_depths]]
        return kw

    def _samples(self, b, r0: int, r1: int) -> dict:
        p = self.plan
        if not (p.response_samples and r0 < p.response_samples):
            return {}
        RS = b["RS"].to_numpy()
        return {r: np.stack([RS[r - r0, self.resp_rows.index(d)] for d in p.response_depths])
                for r in range(r0, min(r1, p.response_samples))}
