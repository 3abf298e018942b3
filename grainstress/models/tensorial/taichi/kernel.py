"""The tensorial models (three-leg, generalised de Gennes and presets) on Taichi, CPU or CUDA.

Same contract as :class:`grainstress.models.tensorial.numpy.TKernel`: the
same Philox4x32-10 numbers (streams, draws, noise blocks of
:mod:`grainstress.models.tensorial.plan`), the same IEEE operations in the same
order (the formulae of :mod:`grainstress.models.tensorial.formulae.emission` and
:mod:`grainstress.models.tensorial.formulae.noise` inlined as ``ti.func``), and per-granule
summaries with the keys, shapes and meaning of
:mod:`grainstress.models.tensorial.numpy_observe`.

Designs (:meth:`TKernel.design_for`; both give the same bits):
:mod:`.tensorial_sweep` (a thread per realisation, rows swept inside one
launch, three-parent register window) and :mod:`.tensorial_rows` (two
launches per row, children parallel over columns); :mod:`.tensorial_physics`
(top row, coefficients, emission), :mod:`.tensorial_observe` (row observers
and granule merges), :mod:`.tensorial_spec` (compile-time layout).  Absent
effects cost nothing: no Philox call for deterministic coefficients, no
response channels or buffers unless a response is observed, no coefficient
rows for constant or side-textured coefficients.
"""
from __future__ import annotations

import numpy as np

from grainstress.backends.taichi import runtime  # first: it keeps Taichi's import banner off
import taichi as ti  # noqa: E402

from grainstress.models.tensorial.plan import TPlan
from grainstress.observables.moments import GRANULE
from grainstress.backends.contract import MAX_FIELDS
from grainstress.backends.contract import BatchResult
from grainstress.backends.taichi.buffers import PARTIAL_BUDGET_BYTES  # bound on PR: sets the rows per chunk (patchable here)
from grainstress.backends.taichi.host import BATCH_BUDGET_BYTES, choose_design, common_summaries, granule_counts, rows_kept
from grainstress.backends.taichi.host import mom as _mom, pair as _pair
from grainstress.backends.taichi.prims import real_type
from grainstress.backends.taichi.programs import spread_for
from grainstress.models.tensorial.taichi.spec import tspec_of
from grainstress.models.tensorial.taichi.sweep import tprogram


class TKernel:
    """Taichi kernel of every tensorial model, specialised on a :class:`TPlan`, on 'cpu' or 'cuda'."""

    backend = "taichi"

    def __init__(self, plan: TPlan, device: str = "cpu", design: str | None = None, b_last: bool | None = None):
        self.device = runtime.ensure(device)
        self.design = design          # None: chosen per batch (design_for)
        self.b_last = b_last          # None: the device's layout (program.b_last)
        self.backend_version = runtime.version()
        self.plan = plan
        self.batch_budget_bytes = BATCH_BUDGET_BYTES[self.device]
        self.rng_calls = 0            # Philox4x32-10 evaluations, counted in the kernels
        self.spec = tspec_of(plan)
        self._buf = None

    def design_for(self, nb: int) -> str:
        """``sweep`` (a thread per realisation) or ``rows`` (parallel over columns); both give the same bits.

        As the q-model (:meth:`grainstress.models.q.taichi.kernel.QKernel.design_for`): on the CPU
        ``rows`` only for rows wider than a tile with fewer than a third of a realisation per thread;
        on CUDA ``sweep`` only for many narrow silos.
        """
        if self.design is not None:
            return self.design
        return choose_design(self.device, self.plan.width, nb)

    # -- buffers ----------------------------------------------------------------
    def _buffers(self, nb: int, b_last: bool) -> "_Buffers":
        if self._buf is None or self._buf.cap < nb or self._buf.b_last != b_last:
            self._buf = _Buffers(self.plan, self.spec, -(-nb // GRANULE) * GRANULE, b_last)
        return self._buf

    # -- one batch --------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p = self.plan
        nb = r1 - r0
        prog = tprogram(p, self.device, self.design_for(nb), self.b_last)
        sp = prog.spec
        buf = self._buffers(nb, prog.b_last)
        buf.RC.fill(0)
        threads = runtime.cpu_threads() if self.device == "cpu" else 1
        spread = spread_for(nb, threads, self.device)
        H, hc = sp.H, buf.rows_per_chunk
        obs = dict(PR=buf.PR, PH=buf.PH, PHC=buf.PHC, PC=buf.PC, RS=buf.RS, PP=buf.PP, FW=buf.FW)
        if prog.design == "rows":
            prog.top(buf.S, buf.RC, nb, r0, p.seed)
        for t0 in range(0, H, hc):
            t1 = min(H, t0 + hc)
            if prog.design == "sweep":
                prog.sweep(S=buf.S, CB=buf.CB, **obs, RC=buf.RC, DX=buf.DX, nb=nb, r0=r0, seed=p.seed, t0=t0, t1=t1,
                           spread=spread)
            else:
                for t in range(t0, t1):
                    prog.observe(S=buf.S, **obs, DX=buf.DX, nb=nb, r0=r0, t=t, tt=t - t0)
                    if t < H - 1:
                        prog.step(S=buf.S, CB=buf.CB, PR=buf.PR, RC=buf.RC, nb=nb, r0=r0, seed=p.seed, t=t, tt=t - t0)
            if sp.NPR:
                prog.reduce_rows(buf.PR, buf.AD, nb, t0, t1 - t0)
        if sp.hist_slots or sp.corr_slots or sp.resp_slots or sp.pres_slots:
            prog.finish(PH=buf.PH, PHC=buf.PHC, PC=buf.PC, RS=buf.RS, PP=buf.PP, AH=buf.AH, HC=buf.HC, AS=buf.AS,
                        AC=buf.AC, AR=buf.AR, AP=buf.AP, nb=nb)
        calls = int(buf.RC.to_numpy()[:nb].sum())
        self.rng_calls += calls
        res = BatchResult(r0, r1, self._granules(sp, buf, nb), *self._rows_kept(sp, buf, r0, r1))
        res.rng_calls = calls
        return res

    # -- results ----------------------------------------------------------------
    def _granules(self, sp, buf: "_Buffers", nb: int) -> list[dict]:
        p = self.plan
        W, H = sp.W, sp.H
        AD = buf.AD.to_numpy() if sp.NPR else None
        AH, HC, AS = ((buf.AH.to_numpy(), buf.HC.to_numpy(), buf.AS.to_numpy()) if sp.hist_slots
                      else (None, None, None))
        AC = buf.AC.to_numpy() if sp.corr_slots else None
        AR = buf.AR.to_numpy() if sp.resp_slots else None
        AP = buf.AP.to_numpy() if sp.pres_slots else None

        def welf(g, name, rows=slice(None)):
            a = sp.C_W + 2 * sp.welford.index(name)
            return AD[g, rows, a], AD[g, rows, a + 1]

        out = []
        for g, c in enumerate(granule_counts(nb)):
            d = common_summaries(p, sp, g, c, AD, sp.C_PROF, HC, AH, AC)
            if sp.pres_slots:
                d["pressure"] = _mom(c, AP[g, :, :, 0], AP[g, :, :, 1])
            if p.response:
                d["centroid"] = _mom(c, *welf(g, "centroid"))
                d["centroid2"] = _mom(c, *welf(g, "centroid2"))
                if sp.resp_slots:
                    d["response"] = _mom(c, AR[g, :, 0, :, 0], AR[g, :, 0, :, 1])
            if p.outflow and H > 1:          # as the reference: no parent row, no outflow
                d["outflow"] = _pair(c, welf(g, "out_t_left", slice(0, H - 1)), welf(g, "out_t_right", slice(0, H - 1)))
            if p.profile:
                d["profile_shear"] = _mom(c * W, AD[g, :, sp.C_PSH], AD[g, :, sp.C_PSH + 1])
            if sp.hist_slots:
                d["hist_sxz"] = _mom(c, AS[g, :, :, 0], AS[g, :, :, 1])
                d["hist_sxz_u"] = _mom(c * W, AH[g, :, 2], AH[g, :, 3])
            if p.response:
                for key, (a, b) in (("peak_mass", ("mass_m", "mass_p")), ("peak_x", ("x_m", "x_p")),
                                    ("peak_var", ("var_m", "var_p"))):
                    d[key] = _pair(c, welf(g, a), welf(g, b))
                d["peak_sep"] = _mom(c, *welf(g, "sep"))
                if sp.resp_slots:
                    d["response_shear"] = _mom(c, AR[g, :, 1, :, 0], AR[g, :, 1, :, 1])
            if p.outflow and H > 1:
                d["outflow_shear"] = _pair(c, welf(g, "out_x_left", slice(0, H - 1)),
                                           welf(g, "out_x_right", slice(0, H - 1)))
            out.append(d)
        return out

    def _rows_kept(self, sp, buf: "_Buffers", r0: int, r1: int):
        """Unaveraged response samples (g_t) and full fields of the first realisations (:func:`.host.rows_kept`)."""
        return rows_kept(self.plan, sp.resp_slots, r0, r1,
                         lambda: buf.RS.to_numpy()[:, :, 0] if sp.resp_slots else None, buf.FW.to_numpy)


class _Buffers:
    """Device buffers of one batch capacity, only for what the plan asks (one-element placeholders otherwise)."""

    def __init__(self, plan: TPlan, sp, cap: int, b_last: bool = False):
        self.cap, self.b_last = cap, b_last
        ng = cap // GRANULE
        real = real_type(plan.precision)
        f64, i64, i32 = ti.f64, ti.i64, ti.i32
        W, H = sp.W, sp.H
        nhd, ncd, nrd, npd = len(sp.hist_slots), len(sp.corr_slots), len(sp.resp_slots), len(sp.pres_slots)
        L, NB2 = plan.corr_max_lag, plan.hist_bins + 2

        def arr(dtype, *shape, need=True):
            return ti.ndarray(dtype, shape) if need else ti.ndarray(dtype, (1,) * len(shape))

        if sp.NPR:
            self.rows_per_chunk = int(max(1, min(H, PARTIAL_BUDGET_BYTES // (cap * sp.NPR * 8))))
        else:
            self.rows_per_chunk = H
        nv = sp.NCB                       # the varying coefficients' rows, then the band phases' rows
        def state(rows, need=True):       # (rows·W per realisation), b first (flat) or b last
            if not need:
                return arr(real, *((1, 1) if b_last else (1,)), need=False)
            return ti.ndarray(real, (rows * W, cap) if b_last else (cap * rows * W,))

        self.S = state(sp.CH * 2)
        self.CB = state(max(nv, 1), need=nv > 0)
        self.PR = arr(f64, cap, self.rows_per_chunk, max(sp.NPR, 1), need=sp.NPR > 0)
        self.PH = arr(f64, cap, nhd, 4, need=nhd > 0)
        self.PHC = arr(i32, cap, nhd, 2, NB2, need=nhd > 0)
        self.PC = arr(f64, cap, ncd, L + 2, need=ncd > 0)
        self.RS = arr(f64, cap, nrd, 2, W, need=nrd > 0)
        self.PP = arr(f64, cap, npd, W, need=npd > 0)
        self.FW = arr(f64, min(cap, MAX_FIELDS), 2 if plan.response else 1, H, W, need=plan.fields)
        self.RC = ti.ndarray(i64, (cap,))
        self.AD = arr(f64, ng, H, max(sp.NAD, 1), need=sp.NPR > 0)
        self.AH = arr(f64, ng, nhd, 4, need=nhd > 0)
        self.HC = arr(i64, ng, nhd, NB2, need=nhd > 0)
        self.AS = arr(f64, ng, nhd, NB2, 2, need=nhd > 0)
        self.AC = arr(f64, ng, ncd, L + 2, 2, need=ncd > 0)
        self.AR = arr(f64, ng, nrd, 2, W, 2, need=nrd > 0)
        self.AP = arr(f64, ng, npd, W, 2, need=npd > 0)
        dx = np.full((H, 4), -1, np.int32)
        for col, slots in enumerate((sp.hist_slots, sp.corr_slots, sp.resp_slots, sp.pres_slots)):
            for j, dep in enumerate(slots):
                dx[dep - 1, col] = j
        self.DX = ti.ndarray(i32, (H, 4))
        self.DX.from_numpy(dx)
