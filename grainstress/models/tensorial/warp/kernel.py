"""The tensorial models on NVIDIA Warp, host side: ``TKernel(plan, device="cpu" | "cuda")``.

Every :class:`~grainstress.models.tensorial.plan.TPlan`: three-leg (eqs. ``wemicro1``/``wemicro2``),
the generalised de Gennes fields (eqs. ``equiF1bis``/``equiF2bis``: constant, random or side-textured
η, η', μ, μ', each random law including the band-limited one with its antithetic pairs, in every scheme:
:mod:`.band`), the presets, the sandpile and the pressure profile.  Same contract as the NumPy reference
(:class:`grainstress.models.tensorial.numpy.TKernel`): ``run_batch(r0, r1)`` returns a ``BatchResult``
whose summaries (stacked, leading granule axis) have the keys, shapes and meaning of
``models/tensorial/numpy_observe.py``; ``rng_calls`` counts Philox evaluations.

This module picks the scheme, sizes the buffers and schedules the kernels of :mod:`.kernels` and the
reductions (:mod:`.reduce`, and those shared with the q-model on
:class:`~grainstress.backends.warp.host.WarpHost`).  The scheme depends on width, precision and response
alone, so a plan always runs the same code whatever the batch: ``REG`` where the row fits in registers
(:func:`.register.fits`; bit-identical to SWEEP), ``SWEEP`` (width <= :attr:`TKernel.sweep_max_width`:
one thread per realisation, all rows of a chunk in one launch), ``ROWS`` (wider: one thread per
(realisation, strip of :attr:`TKernel.rows_strip` columns), one recorded launch per row, each strip
recomputing its two halo parents).  ``GRAINSTRESS_WARP_SCHEME`` = sweep | reg | rows forces one
(benchmarks, tests).  The response peaks need the whole row: one thread per realisation sums them in
two passes over the completed row, as the reference does (inside the sweep; a ``peak_row`` launch per
row in ROWS).  No float atomics: partial sums per row, reduced per granule in a fixed order.
Files: :mod:`.spec` (what the kernels are specialised on), :mod:`.site` (layout, uniforms,
coefficients, observers), :mod:`.band` (the band noise's phases and field), :mod:`.emit` (one row's
emission), :mod:`.register` (the REG row).
"""

import os
from functools import partial

import numpy as np
import warp as wp

from grainstress.models.tensorial.plan import TPlan
from grainstress.backends.contract import BatchResult
from grainstress.models.tensorial.warp import kernels as tk
from grainstress.models.tensorial.warp import reduce as tr
from grainstress.models.tensorial.warp import register as treg
from grainstress.backends.warp import launch
from grainstress.backends.warp.host import WarpHost
from grainstress.models.tensorial.warp.spec import REG, ROWS, SWEEP, make_params, make_spec


class TKernel(WarpHost):
    """Warp kernel of every tensorial model, specialised on a :class:`TPlan` (cached on its spec)."""

    rows_strip = 64                 # columns per ROWS thread (a multiple of K = 4)
    # narrow silos whose row fits in registers run REG (tensorial_register.fits); the environment
    # variable GRAINSTRESS_WARP_SCHEME = sweep | reg | rows forces a scheme (benchmarks, tests)
    use_registers = True
    coalesced = None                # state layout: None = the GPU layouts on CUDA only (tests force True on CPU)
    state = "f"                     # F_t is channel 0 of ``f``
    profile_slots = (("prof", "S1", "S2", "nominal"), ("profx", "X1", "X2", "zeros"))
    outflow_slots = (("out", ("LL", "LR")), ("outx", ("XL", "XR")))
    hist_slots = (("hu", 0, "ones"), ("hv", 2, "hzeros"))

    def __init__(self, plan: TPlan, device: str = "cpu"):
        self._open(plan, device)
        scheme = self._scheme(plan)
        coalesced = device == "cuda" if self.coalesced is None else bool(self.coalesced)
        self.spec = make_spec(plan, scheme, self.rows_strip, coalesced)
        self._compile(tk.build)
        self.prm = make_params(plan)
        self.batch_budget_bytes = self._budget()
        self._const = self._constants()
        self._bufs = None

    def _scheme(self, plan: TPlan) -> str:
        forced = os.environ.get("GRAINSTRESS_WARP_SCHEME", "")
        if forced:
            if forced not in (SWEEP, REG, ROWS):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME: the tensorial kernels run sweep, reg or rows, "
                                 f"got {forced!r}")
            if forced == REG and not treg.fits(plan.precision, plan.width, plan.response,
                                               treg.FORCED_MAX_REGISTERS):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME = 'reg': a {plan.precision} row of width {plan.width} "
                                 f"(response {plan.response}) does not fit in registers (width·2·channels·"
                                 f"words <= {treg.FORCED_MAX_REGISTERS})")
            return forced
        fits = treg.fits(plan.precision, plan.width, plan.response)
        if self.use_registers and fits and plan.width <= self.sweep_max_width:
            return REG
        return ROWS if plan.width > self.sweep_max_width else SWEEP

    def _constants(self):
        c = self._depth_constants()
        dev = self.wp_device
        c["zeros"] = wp.zeros(self.plan.height, dtype=wp.float64, device=dev)
        c["hzeros"] = wp.zeros(max(1, len(self.hist_rows)), dtype=wp.float64, device=dev)
        c["pres_idx"] = self._depth_index(self.pres_rows)
        return c

    def _rows_per_chunk(self, B: int) -> int:
        """Rows per launch (``SWEEP``) or per reduction (``ROWS``): the per-row partial sums of a chunk
        (row slots per strip, 6 peak values with a response) take at most max(budget, state) bytes;
        a scene without per-row observables runs all its rows in one chunk."""
        s, H = self.spec, self.plan.height
        per_row = (s.slots["n_row"] * s.nstrips + (6 if s.response else 0)) * B * 8
        state = 4 * B * s.width * s.precision.itemsize
        rc = max(1, max(self.stats_budget_bytes, state) // per_row) if per_row else H
        return self._clamp_chunk(rc)

    def _response_shape(self, B: int) -> tuple:
        s = self.spec
        return ((2, 2, B, s.width) if not s.coalesced else (2, 2, s.width, B) if s.scheme != ROWS
                else (2, 2, B, s.nstrips * s.strip))

    def _state_shape(self, B: int) -> tuple:
        """F_t, F_x and, in the memory schemes with a band noise, one cache channel per band noise (the
        block's band sums, :func:`.band.cache`)."""
        s = self.spec
        extra = len(s.band) if s.scheme != REG else 0
        return (2 + extra,) + self._response_shape(B)[1:]

    def _add_buffers(self, b: dict):
        p, s, dev, f64 = self.plan, self.spec, self.wp_device, self._f64
        B, G, H, W, rc = b["B"], b["G"], p.height, p.width, b["rc"]
        sl = s.slots
        one3, one4 = (1, 1, 1), (1, 1, 1, 1)
        nhd, nrd, ncd, npd, L = (len(self.hist_rows), len(self.resp_rows), len(self.corr_rows),
                                 len(self.pres_rows), p.corr_max_lag)
        nb = p.hist_bins + 2
        b.update({
            "rows": self._folds(f64, (rc, sl["n_row"], B), s.nstrips) if sl["n_row"] else [f64(*one4)],
            "sxz": wp.zeros((nhd, nb, B) if s.hist else one3, dtype=wp.int32, device=dev),
            "rsbuf": f64(nrd, W, B) if nrd else f64(*one3),
            "pk": f64(rc, 6, B) if p.response else f64(*one3),
        })
        self._outputs(b, {
            "prof": (p.profile, (G, H, 1)), "profx": (p.profile, (G, H, 1)),
            "cen": (p.response, (G, H, 1)), "cen2": (p.response, (G, H, 1)),
            "pm": (p.response, (G, H, 2)), "px": (p.response, (G, H, 2)), "pv": (p.response, (G, H, 2)),
            "ps": (p.response, (G, H, 1)),
            "out": (s.outflow, (G, H - 1, 2)), "outx": (s.outflow, (G, H - 1, 2)),
            "hu": (s.hist, (G, nhd, 1)), "hv": (s.hist, (G, nhd, 1)), "hx": (s.hist, (G, nhd, nb)),
            "resp": (bool(nrd), (G, nrd, W)), "resps": (bool(nrd), (G, nrd, W)),
            "pres": (bool(npd), (G, npd, W)), "corr": (bool(ncd), (G, ncd, L + 2))})

    # -- one batch --------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, s, c, dev = self.plan, self.spec, self._const, self.wp_device
        b, fbuf, nf = self._start(r0, r1)
        k = self.k                      # the batch's kernels (_start: without the fields past the first ones)
        B, S = b["B"], s.nstrips
        b["sxz"].zero_()
        # the row kernels' depth tables and observer buffers, by the kernels' parameter names
        observed = dict(nominal=c["nominal"], hist_idx=c["hist_idx"], resp_idx=c["resp_idx"], pres_idx=c["pres_idx"],
                        nf=nf, rows=b["rows"][0], hub=b["hub"][0], counts=b["counts"], sxz=b["sxz"], rbuf=b["rbuf"],
                        rsbuf=b["rsbuf"], pbuf=b["pbuf"], fbuf=fbuf, ncalls=b["ncalls"])
        top_dim = (B, S) if s.scheme == ROWS else (B, 1)
        wp.launch(k.top, dim=top_dim, device=dev,
                  inputs=launch.inputs(k.top, f=b["f"], g=b["g"], r0=r0, prm=self.prm, **observed))
        if p.response:
            wp.launch(k.peak_row, dim=B, device=dev,
                      inputs=launch.inputs(k.peak_row, g=b["g"], par=0, tl=0, pk=b["pk"], prm=self.prm))
        self._reduce_rows(b, 0, 1, top=True)
        self._corr(b, 0)

        emit = after_row = None
        if s.scheme == ROWS:
            emit = self._record_rows(b, r0, observed)
            if p.response:
                peak = wp.launch(k.peak_row, dim=B, device=dev, record_cmd=True,
                                 inputs=launch.inputs(k.peak_row, g=b["g"], par=0, tl=0, pk=b["pk"], prm=self.prm))
                after_row = partial(self._replay_peak, peak)
        for t, t1 in self._chunks(b["rc"], self.corr_rows):
            if s.scheme != ROWS:
                wp.launch(k.sweep, dim=B, inputs=launch.inputs(k.sweep, f=b["f"], g=b["g"], r0=r0, t0=t, t1=t1,
                                                               prm=self.prm, pk=b["pk"], **observed),
                          device=dev, block_dim=self.sweep_block_dim)
            else:
                self._replay(emit, t, t1, after_row)
            self._reduce_rows(b, t, t1 - t)
            self._corr(b, t1)
        return self._collect(b, r0, r1, fbuf, nf)

    @staticmethod
    def _replay_peak(peak, t: int, tt: int):
        """The recorded ``peak_row`` for row tt + 1, just emitted (parity (tt + 1) % 2), at chunk row tt - t."""
        peak.set_param_by_name("par", (tt + 1) % 2)
        peak.set_param_by_name("tl", tt - t)
        peak.launch()

    # -- reductions (profile, centroid, outflow, a(x) and the folds: WarpHost) -----------
    def _row_extras(self, b, first: int, n: int):
        """The response peaks (m, X, V of each half, their separation) of the chunk's rows."""
        if self.spec.response:
            wp.launch(tr.peaks, dim=(n, b["G"]), device=self.wp_device,
                      inputs=launch.inputs(tr.peaks, P=b["pk"], t_off=first, nb=b["B"],
                                           pm=b["pm"][0], pm2=b["pm"][1], px=b["px"][0], px2=b["px"][1],
                                           pv=b["pv"][0], pv2=b["pv"][1], ps=b["ps"][0], ps2=b["ps"][1]))

    def _collect(self, b, r0: int, r1: int, fbuf, nf: int) -> BatchResult:
        p, s = self.plan, self.spec
        B, G, W, L = b["B"], b["G"], p.width, p.corr_max_lag
        if s.hist:
            self._reduce_hist(b)
            wp.launch(tr.fractions, dim=(len(self.hist_rows), p.hist_bins + 2, G), device=self.wp_device,
                      inputs=launch.inputs(tr.fractions, C=b["sxz"], nb=B, width=float(W), mean=b["hx"][0],
                                           m2=b["hx"][1]))
        self._reduce_depths(b, ("resp", "resps", "pres", "corr"))
        host, counts, calls = self._download(b)
        table = {}
        add = self._adder(host, B, G, table)
        if p.profile:
            add("profile", "prof", W, np.s_[:, :, 0])
            add("profile_shear", "profx", W, np.s_[:, :, 0])
        if s.hist:
            table["hist_counts"] = counts
            add("hist_u", "hu", W, np.s_[:, :, 0])
            add("hist_sxz", "hx", 1)
            add("hist_sxz_u", "hv", W, np.s_[:, :, 0])
        if self.corr_rows:
            add("corr", "corr", 1, np.s_[:, :, :L + 1])
            add("corr_mean", "corr", 1, np.s_[:, :, L + 1])
        if self.pres_rows:
            add("pressure", "pres", 1)
        if p.response:
            add("centroid", "cen", 1, np.s_[:, :, 0])
            add("centroid2", "cen2", 1, np.s_[:, :, 0])
            if self.resp_rows:
                add("response", "resp", 1)
                add("response_shear", "resps", 1)
            add("peak_mass", "pm", 1)
            add("peak_x", "px", 1)
            add("peak_var", "pv", 1)
            add("peak_sep", "ps", 1, np.s_[:, :, 0])
        if s.outflow:
            add("outflow", "out", 1)
            add("outflow_shear", "outx", 1)
        return self._result(b, r0, r1, table, fbuf, nf, calls)


__all__ = ["TKernel"]
