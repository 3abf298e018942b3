"""The scalar q-model (eq. ``liudiscret``) on Taichi, CPU (multi-threaded) or CUDA.

Same contract as :class:`grainstress.models.q.numpy.QKernel`: the same
random numbers (Philox4x32-10, one call per K neighbouring columns), the
same arithmetic in the same order, and per-granule summaries with the same
keys, shapes and meaning.  Three kernel designs, chosen per batch by
:meth:`QKernel.design_for`; all give the same bits:

* ``sweep`` (:mod:`.sweep`): a thread per realisation sweeps its rows inside
  one launch; for narrow silos, where a realisation's rows live in L1;
* ``rows`` (:mod:`.rows`): one launch per row, parallel over (realisation,
  tile); for wide silos with too few realisations to fill the cores;
* ``reg`` (:mod:`.register`): the sweep with the row in registers, for rows
  of at most 64 float32 / 32 float64 values (only when forced: see
  :meth:`QKernel.design_for`).

Section 2.5 effects (:mod:`.physics`): reflecting walls, the sandpile and
Edwards' bias run in both designs (the sweep then uses its two-pass
emit/gather step, not the register window of :mod:`.window`); the pressure
profile is kept after the response rows of ``RS``/``AR``.
"""
from __future__ import annotations

import os

import numpy as np

from grainstress.models.q.plan import QPlan
from grainstress.observables.moments import GRANULE
from grainstress.backends.contract import BatchResult
from grainstress.backends.taichi import runtime
from grainstress.backends.taichi.buffers import Buffers
from grainstress.backends.taichi.host import BATCH_BUDGET_BYTES, choose_design, common_summaries, granule_counts, mom, rows_kept
from grainstress.models.q.taichi.program import DESIGNS, program
from grainstress.models.q.taichi.spec import spec_of
from grainstress.backends.taichi.programs import b_last, spread_for


class QKernel:
    """Taichi q-model kernel specialised on a :class:`QPlan`, on ``device`` 'cpu' or 'cuda'."""

    backend = "taichi"

    def __init__(self, plan: QPlan, device: str = "cpu", design: str | None = None):
        self.device = runtime.ensure(device)
        self.backend_version = runtime.version()
        self.plan = plan
        self.spec = spec_of(plan)
        self.design = design          # None: chosen per batch
        self.batch_budget_bytes = BATCH_BUDGET_BYTES[self.device]
        self.rng_calls = 0            # Philox4x32-10 evaluations, counted in the kernels
        self._bufs: dict[str, Buffers] = {}

    # -- design -----------------------------------------------------------------
    def design_for(self, nb: int) -> str:
        """The kernel design for a batch of ``nb`` realisations: :func:`.host.choose_design` (sweep or rows).

        ``reg`` (:mod:`.register`) is never chosen by itself: on an H100 it ran at 163 G/s against the
        sweep's 172 (narrow float32), and on the CPU, about twice as fast as the sweep, its unrolled row
        compiles for 10-90 s against 3-15 s (benchmarks/RESULTS.md).  ``GRAINSTRESS_TAICHI_DESIGN`` =
        sweep | rows | reg forces a design for every batch."""
        if self.design is not None:
            return self.design
        forced = os.environ.get("GRAINSTRESS_TAICHI_DESIGN", "")
        if forced:
            if forced not in DESIGNS:
                raise ValueError(f"GRAINSTRESS_TAICHI_DESIGN: must be one of {', '.join(DESIGNS)}, got {forced!r}")
            return forced
        return choose_design(self.device, self.plan.width, nb)

    def _buffers(self, design: str, nb: int) -> Buffers:
        buf = self._bufs.get(design)
        if buf is None or buf.cap < nb:
            cap = -(-nb // GRANULE) * GRANULE
            windowed = design != "rows" and program(self.plan, self.device, design).windowed
            buf = Buffers(self.plan, self.spec, cap, b_last(self.device, design), leg_amounts=not windowed)
            self._bufs = {design: buf}   # one live set of buffers per kernel
        return buf

    # -- one batch --------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, sp = self.plan, self.spec
        nb = r1 - r0
        design = self.design_for(nb)
        prog = program(p, self.device, design)
        buf = self._buffers(design, nb)
        buf.RC.fill(0)
        if sp.hist_slots:
            buf.HC.fill(0)
        H, hc = sp.H, buf.rows_per_chunk
        args = dict(S=buf.S, T=buf.T, PR=buf.PR, PH=buf.PH, PC=buf.PC, RS=buf.RS, FW=buf.FW, HC=buf.HC, RC=buf.RC,
                    DX=buf.DX, nb=nb, r0=r0, seed=p.seed)
        threads = runtime.cpu_threads() if self.device == "cpu" else 1
        if design in ("sweep", "reg"):
            spread = spread_for(nb, threads, self.device)
            for t0 in range(0, H, hc):
                t1 = min(H, t0 + hc)
                prog.sweep(**args, t0=t0, t1=t1, spread=spread)
                if sp.NPR:
                    prog.reduce_rows(buf.PR, buf.AD, nb, t0, t1 - t0)
        else:
            prog.top(buf.S, buf.RC, nb, r0, p.seed)
            spread = spread_for(nb * sp.NT, threads, self.device)
            for t0 in range(0, H, hc):
                t1 = min(H, t0 + hc)
                for t in range(t0, t1):
                    prog.row(**args, t=t, tt=t - t0, spread=spread)
                if sp.NPR:
                    prog.reduce_rows(buf.PR, buf.AD, nb, t0, t1 - t0)
        if sp.hist_slots or sp.corr_slots or sp.resp_slots or sp.pres_slots:
            prog.finish(PH=buf.PH, PC=buf.PC, RS=buf.RS, AH=buf.AH, AC=buf.AC, AR=buf.AR, nb=nb)
        calls = int(self._per_real(buf.RC, design)[:nb].sum())
        self.rng_calls += calls
        res = BatchResult(r0, r1, self._granules(buf, nb), *self._rows_kept(buf, design, r0, r1))
        res.rng_calls = calls
        return res

    # -- results ----------------------------------------------------------------
    def _per_real(self, arr, design: str) -> np.ndarray:
        """A per-realisation buffer on the host, realisation axis first."""
        a = arr.to_numpy()
        return np.moveaxis(a, -1, 0) if b_last(self.device, design) else a

    def _granules(self, buf: Buffers, nb: int) -> list[dict]:
        p, sp = self.plan, self.spec
        H = sp.H
        AD = buf.AD.to_numpy() if sp.NAD else None
        AH = buf.AH.to_numpy() if sp.hist_slots else None
        HC = buf.HC.to_numpy() if sp.hist_slots else None
        AC = buf.AC.to_numpy() if sp.corr_slots else None
        AR = buf.AR.to_numpy() if sp.resp_slots or sp.pres_slots else None
        nrd = len(sp.resp_slots)
        out = []
        for g, c in enumerate(granule_counts(nb)):
            d = common_summaries(p, sp, g, c, AD, sp.A_PROF, HC, AH, AC)
            if p.response:
                a = sp.A_CEN
                d["centroid"] = mom(c, AD[g, :, a], AD[g, :, a + 1])
                d["centroid2"] = mom(c, AD[g, :, a + 2], AD[g, :, a + 3])
                if sp.resp_slots:
                    d["response"] = mom(c, AR[g, :nrd, :, 0], AR[g, :nrd, :, 1])
            if sp.pres_slots:
                d["pressure"] = mom(c, AR[g, nrd:, :, 0], AR[g, nrd:, :, 1])
            if p.outflow and H > 1:          # as the reference: no parent row, no outflow
                a = sp.A_OUT
                d["outflow"] = mom(c, AD[g, :H - 1][:, [a, a + 2]], AD[g, :H - 1][:, [a + 1, a + 3]])
            out.append(d)
        return out

    def _rows_kept(self, buf: Buffers, design: str, r0: int, r1: int):
        """Unaveraged response samples and full fields of the first realisations (:func:`.host.rows_kept`)."""
        sp = self.spec
        return rows_kept(self.plan, sp.resp_slots, r0, r1,
                         lambda: self._per_real(buf.RS, design) if sp.resp_slots else None, buf.FW.to_numpy)
