"""The tensorial models on NVIDIA Warp: ``TKernel(plan, device="cpu" | "cuda")``.

Three-leg (eqs. ``wemicro1``/``wemicro2``, p fixed or uniform in [0, p_M]),
the generalised de Gennes fields (eqs. ``equiF1bis``/``equiF2bis``: η, η',
μ, μ' constant, random with the uniform/gaussian/angle laws and correlation
lengths, or side-textured), the presets (RW, μ models, double scalar), the
sandpile and the pressure profile: every :class:`~grainstress.models.tensorial.TPlan`.

Same contract as :class:`grainstress.kernels.numpy.tensorial.TKernel` (the
reference): ``run_batch(r0, r1)`` returns a ``BatchResult`` whose summaries
(stacked, leading granule axis) have the keys, shapes and meaning of
``kernels/numpy/tobserve.py``; ``rng_calls`` counts Philox evaluations (none
for a deterministic scene).

Schemes, chosen by width alone (so a plan always runs the same code):

* ``SWEEP`` (width <= :attr:`TKernel.sweep_max_width`): one thread per
  realisation sweeps all rows of a chunk in one launch; state
  [component][parity][column][realisation] on CUDA (coalesced across
  threads), [component][parity][realisation][column] on the CPU
  (:func:`.tensorial_site.layout`).
* ``ROWS`` (wider): one thread per (realisation, strip of
  :attr:`TKernel.rows_strip` columns), one launch per row (a recorded launch,
  only the row number changes); each strip recomputes its two halo parents.

Statistics: per-thread partial sums per row of a chunk, reduced per granule
in a fixed order (:mod:`.reduce`, :func:`.tensorial_reduce.peaks`,
:func:`.tensorial_reduce.fractions`): no float atomics, the same bits on
every run and for every batch of whole granules.  Shapes: F_t, F_x, g_t, g_x
of a batch: (batch, width) each, stored as described above.

Cost per site and row in ``SWEEP`` (float32): F_t and F_x read and written
once (16 bytes; 32 with a response), a quarter Philox call per noise draw, ~30
flops.  On a GPU this is memory bound: at most ~200 G site-updates/s at the
3.35 TB/s of an H100 SXM, before the Philox work; not yet measured on a GPU.

Files: :mod:`.tensorial_spec` (what the kernels are specialised on, the run-time
numbers, the formulae bound for Warp), :mod:`.tensorial_site` (layout, uniforms,
coefficients, observers), :mod:`.tensorial_emit` (one row's emission),
:mod:`.tensorial_kernels` (the kernels), :mod:`.tensorial_reduce` (their
granule reductions); this module schedules them.

The response peaks (m_h, X_h, V_h) need the whole row: one thread per
realisation sums them in two passes over the completed row, as the reference
does (inside the sweep; a ``peak_row`` launch per row in ``ROWS``).
"""

import os

import numpy as np
import warp as wp

from ...models.tensorial import TPlan
from ...observables.granules import n_granules
from ...observables.moments import GRANULE, Moments
from ..numpy.observe import MAX_FIELDS
from ..numpy.qmodel import BatchResult
from . import reduce
from . import tensorial_kernels as tk
from . import tensorial_reduce as tr
from .tensorial_spec import ROWS, SWEEP, make_params, make_spec

_DEVICES = ("cpu", "cuda")


class TKernel:
    """Warp kernel of every tensorial model, specialised on a :class:`TPlan` (cached on its spec)."""

    backend = "warp"
    sweep_max_width = 1024          # SWEEP up to this width, ROWS beyond
    rows_strip = 64                 # columns per ROWS thread (a multiple of K = 4)
    stats_budget_bytes = 16 << 20   # per-chunk partial sums (at least)
    max_rows_per_chunk = None       # tests lower it to exercise chunking
    coalesced = None                # state layout: None = the GPU layouts on CUDA only (tests force True on CPU)

    def __init__(self, plan: TPlan, device: str = "cpu"):
        if device not in _DEVICES:
            raise ValueError(f"run.device: the warp backend runs on 'cpu' or 'cuda', got {device!r}")
        if not os.environ.get("GRAINSTRESS_WARP_VERBOSE"):
            wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)
        wp.init()
        if device == "cuda" and not wp.is_cuda_available():
            raise RuntimeError("run.device = 'cuda' but Warp finds no CUDA device")
        self.plan = plan
        self.device = device
        self.wp_device = wp.get_device("cuda" if device == "cuda" else "cpu")
        self.backend_version = wp.config.version
        self.rng_calls = 0
        scheme = SWEEP if plan.width <= self.sweep_max_width else ROWS
        coalesced = device == "cuda" if self.coalesced is None else bool(self.coalesced)
        self.spec = make_spec(plan, scheme, self.rows_strip, coalesced)
        self.k = tk.build(self.spec)
        self.prm = make_params(plan)
        self.batch_budget_bytes = self._budget()
        self._const = self._constants()
        self._bufs = None

    def _budget(self) -> int:
        if self.device == "cuda":
            free = getattr(self.wp_device, "free_memory", 8 << 30)
            return int(min(4 << 30, 0.4 * free))
        return 128 << 20

    def _constants(self):
        p, dev = self.plan, self.wp_device
        H = p.height
        self.hist_rows = sorted(set(p.hist_depths))
        self.resp_rows = sorted(set(p.response_depths))
        self.corr_rows = sorted(set(p.corr_depths))
        self.pres_rows = sorted(set(p.pressure_depths))

        def index(depths):
            idx = np.full(H, -1, np.int32)
            for i, d in enumerate(depths):
                idx[d - 1] = i
            return wp.array(idx, dtype=wp.int32, device=dev)

        return {
            "nominal": wp.array(np.asarray(p.nominal_means, np.float64), dtype=wp.float64, device=dev),
            "zeros": wp.zeros(H, dtype=wp.float64, device=dev),
            "ones": wp.array(np.ones(max(1, len(self.hist_rows))), dtype=wp.float64, device=dev),
            "hzeros": wp.zeros(max(1, len(self.hist_rows)), dtype=wp.float64, device=dev),
            "hist_idx": index(self.hist_rows),
            "resp_idx": index(self.resp_rows),
            "pres_idx": index(self.pres_rows),
        }

    def _rows_per_chunk(self, B: int) -> int:
        """Rows per launch (``SWEEP``) or per reduction (``ROWS``): the per-row partial sums of a chunk
        (row slots per strip, 6 peak values with a response) take at most max(budget, state) bytes;
        a scene without per-row observables runs all its rows in one chunk."""
        s, H = self.spec, self.plan.height
        per_row = (s.slots["n_row"] * s.nstrips + (6 if s.response else 0)) * B * 8
        state = 4 * B * s.width * (4 if s.precision == "float32" else 8)
        rc = max(1, max(self.stats_budget_bytes, state) // per_row) if per_row else H
        if self.max_rows_per_chunk:
            rc = min(rc, self.max_rows_per_chunk)
        return int(max(1, min(rc, H - 1)))

    def _buffers(self, B: int):
        if self._bufs is not None and self._bufs["B"] == B:
            return self._bufs
        p, s, dev = self.plan, self.spec, self.wp_device
        real = wp.float32 if p.precision == "float32" else wp.float64
        G, H, W, S = n_granules(B), p.height, p.width, s.nstrips
        sl, rc = s.slots, self._rows_per_chunk(B)
        shape = ((2, 2, B, W) if not s.coalesced else (2, 2, W, B) if s.scheme == SWEEP
                 else (2, 2, B, S * s.strip))

        def f64(*shape):
            return wp.zeros(shape, dtype=wp.float64, device=dev)

        one3, one4 = (1, 1, 1), (1, 1, 1, 1)
        nhd, nrd, ncd, npd, L = (len(self.hist_rows), len(self.resp_rows), len(self.corr_rows),
                                 len(self.pres_rows), p.corr_max_lag)
        nb = p.hist_bins + 2
        b = {
            "B": B, "G": G, "rc": rc,
            "f": wp.zeros(shape, dtype=real, device=dev),
            "g": wp.zeros(shape if p.response else one4, dtype=real, device=dev),
            "rows": self._folds(f64, (rc, sl["n_row"], B), S) if sl["n_row"] else [f64(*one4)],
            "hub": self._folds(f64, (nhd, 4, B), S) if s.hist else [f64(*one4)],
            "counts": wp.zeros((G, nhd, nb) if s.hist else one3, dtype=wp.int64, device=dev),
            "sxz": wp.zeros((nhd, nb, B) if s.hist else one3, dtype=wp.int32, device=dev),
            "rbuf": f64(nrd, W, B) if nrd else f64(*one3),
            "rsbuf": f64(nrd, W, B) if nrd else f64(*one3),
            "pbuf": f64(npd, W, B) if npd else f64(*one3),
            "cbuf": f64(ncd, L + 2, B) if ncd else f64(*one3),
            "ncalls": wp.zeros((B, S), dtype=wp.int64, device=dev),
            "pk": f64(rc, 6, B) if p.response else f64(*one3),
        }
        want = {"prof": (p.profile, (G, H, 1)), "profx": (p.profile, (G, H, 1)),
                "cen": (p.response, (G, H, 1)), "cen2": (p.response, (G, H, 1)),
                "pm": (p.response, (G, H, 2)), "px": (p.response, (G, H, 2)), "pv": (p.response, (G, H, 2)),
                "ps": (p.response, (G, H, 1)),
                "out": (s.outflow, (G, H - 1, 2)), "outx": (s.outflow, (G, H - 1, 2)),
                "hu": (s.hist, (G, nhd, 1)), "hv": (s.hist, (G, nhd, 1)), "hx": (s.hist, (G, nhd, nb)),
                "resp": (bool(nrd), (G, nrd, W)), "resps": (bool(nrd), (G, nrd, W)),
                "pres": (bool(npd), (G, npd, W)), "corr": (bool(ncd), (G, ncd, L + 2))}
        b["outputs"] = [key for key, (on, _) in want.items() if on]
        for key in b["outputs"]:
            b[key] = (f64(*want[key][1]), f64(*want[key][1]))
        self._bufs = b
        return b

    @staticmethod
    def _folds(f64, lead, S):
        out = [f64(*lead, S)]
        while S > 1:
            S = -(-S // reduce.FOLD)
            out.append(f64(*lead, S))
        return out

    def _fold(self, levels, n):
        for x, y in zip(levels[:-1], levels[1:]):
            wp.launch(reduce.fold, dim=(n,) + tuple(y.shape[1:]), inputs=[x, y], device=self.wp_device)
        return levels[-1]

    # -- one batch --------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, s, k, c, dev = self.plan, self.spec, self.k, self._const, self.wp_device
        B = r1 - r0
        b = self._buffers(B)
        H, S = p.height, s.nstrips
        nf = max(0, min(r1, MAX_FIELDS) - r0) if p.fields else 0
        fbuf = (wp.zeros((nf, 2 if p.response else 1, H, p.width), dtype=wp.float64, device=dev)
                if nf else wp.zeros((1, 1, 1, 1), dtype=wp.float64, device=dev))
        b["counts"].zero_()
        b["sxz"].zero_()
        b["ncalls"].zero_()
        common = [c["nominal"], c["hist_idx"], c["resp_idx"], c["pres_idx"], nf, b["rows"][0], b["hub"][0],
                  b["counts"], b["sxz"], b["rbuf"], b["rsbuf"], b["pbuf"], fbuf, b["ncalls"]]
        top_dim = (B, S) if s.scheme == ROWS else (B, 1)
        wp.launch(k.top, dim=top_dim, inputs=[b["f"], b["g"], r0, self.prm] + common, device=dev)
        if p.response:
            wp.launch(k.peak_row, dim=B, inputs=[b["g"], 0, 0, b["pk"], self.prm], device=dev)
        self._reduce_rows(b, 0, 1, top=True)
        self._corr(b, 0)

        emit = peak = None
        if s.scheme == ROWS:
            emit = wp.launch(k.emit, dim=(B, S), inputs=[b["f"], b["g"], r0, 0, 0, self.prm] + common,
                             device=dev, record_cmd=True)
            if p.response:
                peak = wp.launch(k.peak_row, dim=B, inputs=[b["g"], 0, 0, b["pk"], self.prm], device=dev,
                                 record_cmd=True)
        t = 0
        cuts = [d - 1 for d in self.corr_rows if d > 1]
        while t < H - 1:
            t1 = min(H - 1, t + b["rc"], min([x for x in cuts if x > t], default=H))
            if s.scheme == SWEEP:
                wp.launch(k.sweep, dim=B, inputs=[b["f"], b["g"], r0, t, t1, self.prm] + common + [b["pk"]],
                          device=dev)
            else:
                emit.set_param_by_name("t0", t)
                for tt in range(t, t1):
                    emit.set_param_by_name("t", tt)
                    emit.launch()
                    if peak is not None:
                        peak.set_param_by_name("par", (tt + 1) % 2)
                        peak.set_param_by_name("tl", tt - t)
                        peak.launch()
            self._reduce_rows(b, t, t1 - t)
            self._corr(b, t1)
            t = t1
        return self._collect(b, r0, r1, fbuf, nf)

    # -- reductions ---------------------------------------------------------------
    def _reduce_rows(self, b, t: int, n: int, top: bool = False):
        """Granule moments of the chunk's rows: children t+1..t+n (row 0 for the top), parents t.. (outflow)."""
        p, s, dev, c = self.plan, self.spec, self.wp_device, self._const
        sl, G, B, W = s.slots, b["G"], b["B"], p.width
        if not sl["n_row"]:
            return
        rows = self._fold(b["rows"], n)
        first = 0 if top else t + 1
        if s.profile:
            wp.launch(reduce.shifted, dim=(G, n), device=dev,
                      inputs=[rows, sl["S1"], sl["S2"], c["nominal"], first, W, B, b["prof"][0], b["prof"][1], 0])
            wp.launch(reduce.shifted, dim=(G, n), device=dev,
                      inputs=[rows, sl["X1"], sl["X2"], c["zeros"], first, W, B, b["profx"][0], b["profx"][1], 0])
        if s.response:
            for key, sq in (("cen", 0), ("cen2", 1)):
                wp.launch(reduce.twopass4, dim=(G, n), device=dev,
                          inputs=[rows, sl["CX"], sq, first, B, b[key][0], b[key][1], 0])
            wp.launch(tr.peaks, dim=(G, n), device=dev,
                      inputs=[b["pk"], first, B, *b["pm"], *b["px"], *b["pv"], *b["ps"]])
        if s.outflow and not top:
            for key, slots in (("out", ("LL", "LR")), ("outx", ("XL", "XR"))):
                for side, slot in enumerate(slots):
                    wp.launch(reduce.twopass4, dim=(G, n), device=dev,
                              inputs=[rows, sl[slot], 0, t, B, b[key][0], b[key][1], side])

    def _corr(self, b, row: int):
        d = row + 1
        if d not in self.corr_rows:
            return
        p = self.plan
        wp.launch(self.k.corr, dim=(b["B"], p.corr_max_lag + 2), device=self.wp_device,
                  inputs=[b["f"], row % 2, p.nominal_means[row], self.corr_rows.index(d), p.corr_max_lag,
                          b["cbuf"], float(p.width)])

    def _collect(self, b, r0: int, r1: int, fbuf, nf: int) -> BatchResult:
        p, s, dev, c = self.plan, self.spec, self.wp_device, self._const
        B, G, W = b["B"], b["G"], p.width
        nhd = len(self.hist_rows)
        if s.hist:
            hub = self._fold(b["hub"], nhd)
            for key, a, shift in (("hu", 0, c["ones"]), ("hv", 2, c["hzeros"])):
                wp.launch(reduce.shifted, dim=(G, nhd), device=dev,
                          inputs=[hub, a, a + 1, shift, 0, W, B, b[key][0], b[key][1], 0])
            wp.launch(tr.fractions, dim=(G, nhd, p.hist_bins + 2), device=dev,
                      inputs=[b["sxz"], B, float(W), b["hx"][0], b["hx"][1]])
        for key, buf, on in (("resp", "rbuf", self.resp_rows), ("resps", "rsbuf", self.resp_rows),
                             ("pres", "pbuf", self.pres_rows)):
            if on:
                wp.launch(reduce.twopass3, dim=(G, len(on), W), device=dev,
                          inputs=[b[buf], B, b[key][0], b[key][1]])
        if self.corr_rows:
            wp.launch(reduce.twopass3, dim=(G, len(self.corr_rows), p.corr_max_lag + 2), device=dev,
                      inputs=[b["cbuf"], B, b["corr"][0], b["corr"][1]])
        host = {key: (b[key][0].numpy().copy(), b[key][1].numpy().copy()) for key in b["outputs"]}
        counts = b["counts"].numpy().copy() if s.hist else None
        calls = int(b["ncalls"].numpy().sum())
        self.rng_calls += calls

        sizes = np.array([min(GRANULE, B - GRANULE * i) for i in range(G)], np.int64)
        L = p.corr_max_lag
        table = {}

        def add(key, src, per, sel=np.s_[...]):
            mean, m2 = host[src][0][sel], host[src][1][sel]
            n = np.broadcast_to((sizes * per).reshape((G,) + (1,) * (mean.ndim - 1)), mean.shape)
            table[key] = Moments(n, mean, m2)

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

        samples, fields = {}, {}
        ns = max(0, min(r1, p.response_samples) - r0)
        if p.response and ns > 0:
            rb = b["rbuf"].numpy() if self.resp_rows else None
            for j in range(ns):
                smp = np.zeros((len(p.response_depths), W))
                for u, dep in enumerate(self.resp_rows):
                    smp[p.response_depths.index(dep)] = rb[u, :, j]
                samples[r0 + j] = smp
        if nf:
            fb = fbuf.numpy().copy()
            for j in range(nf):
                fields[r0 + j] = fb[j]
        res = BatchResult(r0, r1, table, samples, fields)
        res.rng_calls = calls
        return res


__all__ = ["TKernel"]
