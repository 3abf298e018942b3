"""The scalar q-model on NVIDIA Warp: ``QKernel(plan, device="cpu" | "cuda")``.

Same contract as :class:`grainstress.kernels.numpy.qmodel.QKernel` (the
reference): ``run_batch(r0, r1)`` returns a ``BatchResult`` whose granule
summaries have the keys, shapes and meaning of ``kernels/numpy/observe.py``.

Section 2.5 effects (reflecting walls, the sandpile, Edwards' bias:
:mod:`.features`, compiled into the SWEEP and ROWS emission only when the
plan has them) route a narrow plan to SWEEP, never to the register schemes;
the pressure profile (a copy of the stored row at each pressure depth, the
``press`` kernel) works with every scheme.

Scheme, chosen per plan (by width alone, so that a plan always runs the same
code and its results never depend on the batch size):

* ``SWEEP`` (width <= :attr:`QKernel.sweep_max_width`): one thread per
  realisation sweeps the rows of a chunk in one launch.  State laid out
  [parity][column][realisation] (neighbouring threads, neighbouring
  addresses), double buffered; parents are read a tile of 8 ahead so that
  loads overlap the Philox work; one Philox call serves K = 4 (float32) or 2
  (float64) parents.  Narrow silos come with many realisations per batch, so
  there are enough threads, and no launch per row.
* ``ROWS`` (wider): one thread per (realisation, strip of 16·K columns), one
  launch per row, replayed from a recorded launch (only the row number
  changes, so the Python cost per row is a few microseconds); strip-major
  state layout, coalesced whatever the batch.  A handful of realisations of
  10^6 columns still gives 10^5 threads.  Each strip recomputes its N-1 halo
  parents (1/16 extra Philox work for N = 2).

Statistics: kernels write per-thread partial sums for the rows of a chunk;
fixed-order reduction kernels (:mod:`.reduce`) turn them into per-granule
moments before the next chunk overwrites them (no float atomics: the same
bits on every run).  Memory is O(batch·width) for the state plus
O(batch·rows per chunk) for the partial sums, whatever the height.

Measured on one GPU (N = 2 uniform, profile at every depth, histogram at the
bottom; "device" = kernels, reductions and copies back, without the
per-granule Python assembly), H100 SXM:

==========================  =========  ========  ================
batch x width x height      precision  scheme    device G sites/s
==========================  =========  ========  ================
262144 x 32 x 256           float32    SWEEP     155
262144 x 32 x 256           float64    SWEEP     100
16384 x 1024 x 256          float32    SWEEP      84
64 x 2^20 x 32              float32    ROWS       58
64 x 2^20 x 32              float64    ROWS       50
==========================  =========  ========  ================

End to end, building one dict of Moments per 32 realisations and folding
them one by one in the runner cost ~50-250 ms per 262144 realisations on the
host, more than the kernels (measured above).  ``run_batch`` now returns the
summaries stacked (leading granule axis), and the runner's
:class:`~grainstress.observables.moments.MergeTree` merges them in log2 steps;
that end-to-end path has not been re-measured on a GPU yet.
"""

import os

import numpy as np
import warp as wp

from ...formulae import lattice
from ...models.qmodel import QPlan
from ...observables.granules import n_granules
from ...observables.moments import GRANULE, Moments
from ..numpy.observe import MAX_FIELDS
from ..numpy.qmodel import BatchResult
from . import kernels, reduce, register, strip, tile
from .spec import REG, ROWS, SWEEP, TILE, make_params, make_spec

_DEVICES = {"cpu": "cpu", "cuda": "cuda"}


class QKernel:
    """Warp q-model kernel specialised on a :class:`QPlan` (kernels cached on the plan's spec)."""

    backend = "warp"
    sweep_max_width = 1024          # SWEEP up to this width, ROWS beyond
    # narrow silos whose row fits in registers run REG (register.MAX_WIDTH); the environment
    # variable GRAINSTRESS_WARP_SCHEME = sweep | reg | rows forces a scheme (benchmarks, tests)
    use_registers = True
    rows_strip_calls = 16           # Philox blocks per ROWS strip (strip = 16·K columns)
    stats_budget_bytes = 16 << 20   # per-chunk partial sums (at least; see _rows_per_chunk)
    max_rows_per_chunk = None       # tests lower it to exercise chunking

    def __init__(self, plan: QPlan, device: str = "cpu"):
        if device not in _DEVICES:
            raise ValueError(f"run.device: the warp backend runs on 'cpu' or 'cuda', got {device!r}")
        if not os.environ.get("GRAINSTRESS_WARP_VERBOSE"):
            # Warp's banner and per-module compile lines would interleave with the progress bar
            wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)
        wp.init()
        if device == "cuda" and not wp.is_cuda_available():
            raise RuntimeError("run.device = 'cuda' but Warp finds no CUDA device")
        self.plan = plan
        self.device = device
        self.wp_device = wp.get_device("cuda" if device == "cuda" else "cpu")
        self.backend_version = wp.config.version
        self.rng_calls = 0   # Philox evaluations made (a deterministic scene makes none)
        scheme = self._scheme(plan)
        self.spec = make_spec(plan, scheme, self._strip(plan))
        self.k = kernels.build(self.spec)
        self.prm = make_params(plan)
        self.batch_budget_bytes = self._budget()
        self._const = self._constants()
        self._bufs = None
        self._n_tiles = -(-plan.width // strip.TILE)

    # -- set-up ---------------------------------------------------------------
    def _strip(self, plan: QPlan) -> int:
        """Columns per strip of ROWS and TILE: ``rows_strip_calls`` Philox blocks."""
        return self.rows_strip_calls * (4 if plan.precision == "float32" else 2)

    def _tile(self, plan: QPlan):
        return tile.geometry(plan.precision, plan.width, plan.legs, plan.response, self._strip(plan))

    def _scheme(self, plan: QPlan) -> str:
        forced = os.environ.get("GRAINSTRESS_WARP_SCHEME", "")
        if forced:
            if forced not in (SWEEP, REG, ROWS, TILE):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME: must be one of sweep, reg, rows, tile, got {forced!r}")
            if forced == TILE and (_emitter_features(plan) or not self._tile(plan)):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME = 'tile': this plan has no tile geometry (needs "
                                 f"width % {self._strip(plan)} == 0, no walls/pile/bias and a window that "
                                 f"fits in registers)")
            if forced == REG and _emitter_features(plan):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME = 'reg': the REG scheme does not implement "
                                 f"{', '.join(_emitter_features(plan))}; use 'sweep' or 'rows'")
            if forced == REG and not register.fits(plan.precision, plan.width, plan.response):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME = 'reg': a {plan.precision} row of width {plan.width} "
                                 f"(response {plan.response}) does not fit in registers "
                                 f"(width·channels <= {register.MAX_WIDTH[plan.precision]})")
            return forced
        if self.use_registers and not _emitter_features(plan):
            if plan.width <= self.sweep_max_width and register.fits(plan.precision, plan.width, plan.response):
                return REG
            if self._tile(plan):
                return TILE
        # walls, pile and bias are compiled into SWEEP and ROWS only
        return ROWS if plan.width > self.sweep_max_width else SWEEP

    def _budget(self) -> int:
        if self.device == "cuda":
            free = getattr(self.wp_device, "free_memory", 8 << 30)
            return int(min(4 << 30, 0.4 * free))
        return 128 << 20

    def _constants(self):
        p, dev = self.plan, self.wp_device
        H = p.height
        self.hist_rows = sorted(set(p.hist_depths))     # row order, as the reference stacks them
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
            "xshift": wp.array(np.array([lattice.row_shift(p.legs, t) for t in range(H)], np.float64),
                               dtype=wp.float64, device=dev),
            "hist_idx": index(self.hist_rows),
            "resp_idx": index(self.resp_rows),
            "ones": wp.array(np.ones(max(1, len(self.hist_rows))), dtype=wp.float64, device=dev),
        }

    def _rows_per_chunk(self, B: int) -> int:
        s = self.spec
        H = self.plan.height
        per_row = max(1, s.slots["n_row"]) * B * s.nstrips * 8
        state = 2 * B * s.width * (4 if s.precision == "float32" else 8)
        rc = max(1, max(self.stats_budget_bytes, state) // per_row)
        if not s.slots["n_row"]:
            rc = H   # no per-row sums to store: one launch sweeps every row (cut only by corr/pressure depths)
        if self.max_rows_per_chunk:
            rc = min(rc, self.max_rows_per_chunk)
        return int(max(1, min(rc, H - 1)))

    def _buffers(self, B: int):
        if self._bufs is not None and self._bufs["B"] == B:
            return self._bufs
        p, s, dev = self.plan, self.spec, self.wp_device
        real = wp.float32 if p.precision == "float32" else wp.float64
        G, H, W, S = n_granules(B), p.height, p.width, s.nstrips
        sl = s.slots
        rc = self._rows_per_chunk(B)
        shape = (2, B, S * s.strip) if s.strips else (2, W, B)

        def f64(*shape):
            return wp.zeros(shape, dtype=wp.float64, device=dev)

        one3, one4 = (1, 1, 1), (1, 1, 1, 1)
        nrd, ncd, L = len(self.resp_rows), len(self.corr_rows), p.corr_max_lag
        b = {
            "B": B, "G": G, "rc": rc,
            "w": wp.zeros(shape, dtype=real, device=dev),
            "g": wp.zeros(shape if p.response else one3, dtype=real, device=dev),
            "rows": self._folds(f64, (rc, max(1, sl["n_row"]), B), S),
            "hub": self._folds(f64, (len(self.hist_rows), 2, B), S) if s.hist else [f64(*one4)],
            "counts": wp.zeros((G, len(self.hist_rows), p.hist_bins + 2) if s.hist else one3,
                               dtype=wp.int64, device=dev),
            "rbuf": f64(nrd, W, B) if nrd else f64(*one3),
            "cbuf": f64(ncd, L + 2, B) if ncd else f64(*one3),
            "pbuf": f64(len(self.pres_rows), W, B) if self.pres_rows else f64(*one3),
            "ncalls": wp.zeros((B, S), dtype=wp.int64, device=dev),
        }
        # per-granule outputs, only for the observables the plan asks for
        nhd = len(self.hist_rows)
        want = {"prof": (p.profile, (G, H, 1)), "cen": (p.response, (G, H, 1)), "cen2": (p.response, (G, H, 1)),
                "out": (s.outflow, (G, H - 1, 2)), "hu": (s.hist, (G, nhd, 1)),
                "resp": (bool(nrd), (G, nrd, W)), "corr": (bool(ncd), (G, ncd, L + 2)),
                "pres": (bool(self.pres_rows), (G, len(self.pres_rows), W))}
        b["outputs"] = [key for key, (on, _) in want.items() if on]
        for key in b["outputs"]:
            b[key] = (f64(*want[key][1]), f64(*want[key][1]))
        self._bufs = b
        return b

    @staticmethod
    def _folds(f64, lead, S):
        """The per-strip buffer (lead..., S) and its fold levels down to one strip."""
        out = [f64(*lead, S)]
        while S > 1:
            S = -(-S // reduce.FOLD)
            out.append(f64(*lead, S))
        return out

    def _fold(self, levels, n):
        """Sum the strips of the first n rows of ``levels[0]`` into ``levels[-1]`` (fixed order)."""
        for x, y in zip(levels[:-1], levels[1:]):
            wp.launch(reduce.fold, dim=(n,) + tuple(y.shape[1:]), inputs=[x, y], device=self.wp_device)
        return levels[-1]

    # -- one batch --------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, s, k, c, dev = self.plan, self.spec, self.k, self._const, self.wp_device
        B = r1 - r0
        b = self._buffers(B)
        G, H, S = b["G"], p.height, s.nstrips
        nf = max(0, min(r1, MAX_FIELDS) - r0) if p.fields else 0
        fbuf = (wp.zeros((nf, 2 if p.response else 1, H, p.width), dtype=wp.float64, device=dev)
                if nf else wp.zeros((1, 1, 1, 1), dtype=wp.float64, device=dev))
        b["counts"].zero_()
        b["ncalls"].zero_()
        common = [c["nominal"], c["xshift"], c["hist_idx"], c["resp_idx"], nf, b["rows"][0], b["hub"][0],
                  b["counts"], b["rbuf"], fbuf, b["ncalls"]]

        top_dim = (B, S) if s.strips else (B, 1)
        wp.launch(k.top, dim=top_dim, inputs=[b["w"], b["g"], r0, self.prm] + common, device=dev)
        self._reduce_rows(b, 0, 1, top=True)
        self._corr(b, 0)
        self._press(b, 0)

        emit = None
        if s.scheme == ROWS:
            emit = wp.launch(k.emit, dim=(B, S), inputs=[b["w"], b["g"], r0, 0, 0, self.prm] + common,
                             device=dev, record_cmd=True)
        t = 0
        cuts = [d - 1 for d in self.corr_rows + self.pres_rows if d > 1]
        while t < H - 1:
            t1 = min(H - 1, t + b["rc"], min([x for x in cuts if x > t], default=H))
            if s.scheme == TILE:
                self._tiles(b, r0, t, t1, common)
            elif s.scheme != ROWS:
                wp.launch(k.sweep, dim=B, inputs=[b["w"], b["g"], r0, t, t1, self.prm] + common + [self._n_tiles],
                          device=dev)
            else:
                emit.set_param_by_name("t0", t)
                for tt in range(t, t1):
                    emit.set_param_by_name("t", tt)
                    emit.launch()
            self._reduce_rows(b, t, t1 - t)
            self._corr(b, t1)
            self._press(b, t1)
            t = t1
        return self._collect(b, r0, r1, fbuf, nf)

    def _tiles(self, b, r0: int, t: int, t1: int, common):
        """Rows t+1..t1 in launches of an odd number of rows, at most ``tile_rows`` (see :mod:`.tile`)."""
        k, ta = self.k, t
        while ta < t1:
            n = min(k.tile_rows, t1 - ta)
            if n % 2 == 0:
                n -= 1
            wp.launch(k.tiles, dim=(b["B"], self.spec.nstrips), device=self.wp_device,
                      inputs=[b["w"], b["g"], r0, ta, ta + n, t, self.prm] + common)
            ta += n

    # -- reductions ---------------------------------------------------------------
    def _reduce_rows(self, b, t: int, n: int, top: bool = False):
        """Granule moments of the chunk's rows: children t+1..t+n (profile, centroid), parents t.. (outflow)."""
        p, s, dev = self.plan, self.spec, self.wp_device
        sl, G, B = s.slots, b["G"], b["B"]
        if not sl["n_row"]:
            return
        rows = self._fold(b["rows"], n)
        first_child = 0 if top else t + 1
        if s.profile:
            wp.launch(reduce.shifted, dim=(G, n), device=dev,
                      inputs=[rows, sl["S1"], sl["S2"], self._const["nominal"], first_child, p.width, B,
                              b["prof"][0], b["prof"][1], 0])
        if s.response:
            for key, sq in (("cen", 0), ("cen2", 1)):
                wp.launch(reduce.twopass4, dim=(G, n), device=dev,
                          inputs=[rows, sl["CX"], sq, first_child, B, b[key][0], b[key][1], 0])
        if s.outflow and not top:
            for side, slot in enumerate(("LL", "LR")):
                wp.launch(reduce.twopass4, dim=(G, n), device=dev,
                          inputs=[rows, sl[slot], 0, t, B, b["out"][0], b["out"][1], side])

    def _corr(self, b, row: int):
        d = row + 1
        if d not in self.corr_rows:
            return
        p = self.plan
        wp.launch(self.k.corr, dim=(b["B"], p.corr_max_lag + 2), device=self.wp_device,
                  inputs=[b["w"], row % 2, p.nominal_means[row], self.corr_rows.index(d), p.corr_max_lag,
                          b["cbuf"], float(p.width)])

    def _press(self, b, row: int):
        """Copy w of a stored row at a pressure depth into ``pbuf`` (float64, as the reference)."""
        d = row + 1
        if d in self.pres_rows:
            wp.launch(self.k.press, dim=(b["B"], self.plan.width), device=self.wp_device,
                      inputs=[b["w"], row % 2, self.pres_rows.index(d), b["pbuf"]])

    def _collect(self, b, r0: int, r1: int, fbuf, nf: int) -> BatchResult:
        p, s, dev = self.plan, self.spec, self.wp_device
        B, G, H, W = b["B"], b["G"], p.height, p.width
        if s.hist:
            wp.launch(reduce.shifted, dim=(G, len(self.hist_rows)), device=dev,
                      inputs=[self._fold(b["hub"], len(self.hist_rows)), 0, 1, self._const["ones"], 0, W, B,
                              b["hu"][0], b["hu"][1], 0])
        if self.resp_rows:
            wp.launch(reduce.twopass3, dim=(G, len(self.resp_rows), W), device=dev,
                      inputs=[b["rbuf"], B, b["resp"][0], b["resp"][1]])
        if self.corr_rows:
            wp.launch(reduce.twopass3, dim=(G, len(self.corr_rows), p.corr_max_lag + 2), device=dev,
                      inputs=[b["cbuf"], B, b["corr"][0], b["corr"][1]])
        if self.pres_rows:
            wp.launch(reduce.twopass3, dim=(G, len(self.pres_rows), W), device=dev,
                      inputs=[b["pbuf"], B, b["pres"][0], b["pres"][1]])
        # one host copy per array (device buffers are reused by the next batch), then views per granule
        host = {key: (b[key][0].numpy().copy(), b[key][1].numpy().copy()) for key in b["outputs"]}
        counts = b["counts"].numpy().copy() if s.hist else None
        calls = int(b["ncalls"].numpy().sum())
        self.rng_calls += calls

        sizes = np.array([min(GRANULE, B - GRANULE * i) for i in range(G)], np.int64)
        L = p.corr_max_lag
        table = {}   # key -> Moments / counts with a leading granule axis

        def add(key, src, per, sel=np.s_[...]):
            mean, m2 = host[src][0][sel], host[src][1][sel]
            n = np.broadcast_to((sizes * per).reshape((G,) + (1,) * (mean.ndim - 1)), mean.shape)
            table[key] = Moments(n, mean, m2)

        if p.profile:
            add("profile", "prof", W, np.s_[:, :, 0])
        if s.hist:
            add("hist_u", "hu", W, np.s_[:, :, 0])
        if p.response:
            add("centroid", "cen", 1, np.s_[:, :, 0])
            add("centroid2", "cen2", 1, np.s_[:, :, 0])
            if self.resp_rows:
                add("response", "resp", 1)
        if self.corr_rows:
            add("corr", "corr", 1, np.s_[:, :, :L + 1])
            add("corr_mean", "corr", 1, np.s_[:, :, L + 1])
        if s.outflow:
            add("outflow", "out", 1)
        if self.pres_rows:
            add("pressure", "pres", 1)
        if s.hist:
            table["hist_counts"] = counts
        # stacked summaries (leading granule axis): no per-granule Python assembly; the runner's
        # MergeTree merges them level by level
        granules = table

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
        res = BatchResult(r0, r1, granules, samples, fields)
        res.rng_calls = calls
        return res


def _emitter_features(plan: QPlan) -> list[str]:
    """The section 2.5 effects of ``plan`` compiled into the row emission (SWEEP and ROWS only)."""
    return [n for n, on in (("reflecting walls", plan.boundary == "reflecting"), ("sandpile", bool(plan.pile_c)),
                            ("Edwards bias", bool(plan.bias_v0))) if on]
