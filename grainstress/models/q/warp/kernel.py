"""The scalar q-model on NVIDIA Warp, host side: ``QKernel(plan, device="cpu" | "cuda")``.

Same contract as the NumPy reference (:class:`grainstress.models.q.numpy.QKernel`): ``run_batch(r0, r1)``
returns a ``BatchResult`` whose granule summaries have the keys, shapes and meaning of
``backends/numpy/observe.py``.  This module picks the scheme, sizes the buffers and schedules the
kernels of :mod:`.kernels` and the shared fixed-order reductions (:class:`~grainstress.backends.warp.host.WarpHost`).

The scheme is chosen per plan, by width alone, so that a plan always runs the same code and its results
never depend on the batch size: ``REG`` (:mod:`.register`) and ``TILE`` (:mod:`.tile`) keep the row in
registers where it fits; ``SWEEP`` (width <= :attr:`QKernel.sweep_max_width`) has one thread per
realisation sweep the rows of a chunk in one launch; ``ROWS`` (wider) has one thread per (realisation,
strip of 16·K columns) and one recorded launch per row, replayed with only the row number changed.
The section 2.5 effects (walls, sandpile, bias: :mod:`.features`) are compiled into SWEEP and ROWS
only, so they route a narrow plan to SWEEP; the pressure profile works with every scheme.

Kernels write per-thread partial sums for the rows of a chunk, which fixed-order reductions turn into
per-granule moments before the next chunk (no float atomics: the same bits on every run); memory is
O(batch·width) for the state plus O(batch·rows per chunk) for the sums.  Measured rates:
benchmarks/RESULTS.md.
"""

import os

import numpy as np
import warp as wp

from grainstress.formulae import lattice
from grainstress.models.q.plan import QPlan
from grainstress.backends.contract import BatchResult
from grainstress.models.q.warp import kernels
from grainstress.models.q.warp import register
from grainstress.models.q.warp import strip
from grainstress.models.q.warp import tile
from grainstress.backends.warp import launch
from grainstress.backends.warp.host import WarpHost
from grainstress.models.q.warp.spec import REG, ROWS, SWEEP, TILE, make_params, make_spec
from grainstress.backends.precision import Precision


class QKernel(WarpHost):
    """Warp q-model kernel specialised on a :class:`QPlan` (kernels cached on the plan's spec)."""

    # narrow silos whose row fits in registers run REG (register.MAX_WIDTH); the environment
    # variable GRAINSTRESS_WARP_SCHEME = sweep | reg | rows forces a scheme (benchmarks, tests)
    use_registers = True
    reg_one_body = False            # REG, even N, periodic: one row body for both parities (spec.one_body)
    rows_strip_calls = 16           # Philox blocks per ROWS strip (strip = 16·K columns)
    # TILE strips are at most this many columns: float32 strips of 32 columns ran 534 G/s against
    # 462 for strips of 64 (H100, 4096 x 1024 columns, benchmarks/RESULTS.md, fourth session)
    tile_strip_max_columns = 32
    # TILE rows per launch (odd; 0: tile.ROWS_PER_LAUNCH = 15, or tile_rows_with_response with a response): the
    # halos grow with T, the launches shrink; the bits do not depend on it.  With the response's second window
    # the kernel spills (1.5 KB a thread at T = 15, 1.1 KB at 7): 4096 x 1024 x 1024, open sides, f32, H200,
    # one run_batch with the response ran 72.0 ms at T = 15 and 60.1 ms at T = 7, while the histogram-only
    # medium and wide shapes ran 536 and 403 G/s at T = 15 against 511 and 393 at 7 (benchmarks/RESULTS.md §0)
    tile_rows_per_launch = 0
    tile_rows_with_response = 7

    def __init__(self, plan: QPlan, device: str = "cpu"):
        self._open(plan, device)
        scheme = self._scheme(plan)
        strip_cols = (self.tile_strip if scheme == TILE else self.rows_strip)(plan.precision)
        self.spec = make_spec(plan, scheme, strip_cols, self.reg_one_body, self._tile_rows(plan))
        self._compile(kernels.build)
        self.prm = make_params(plan)
        self.batch_budget_bytes = self._budget()
        self._const = self._constants()
        self._bufs = None
        self._n_tiles = -(-plan.width // strip.TILE)

    # -- set-up ---------------------------------------------------------------
    @classmethod
    def rows_strip(cls, precision: str) -> int:
        """Columns per strip of ROWS: ``rows_strip_calls`` Philox blocks (of 4 float32 or 2 float64 draws)."""
        return cls.rows_strip_calls * Precision(precision).columns_per_call

    @classmethod
    def tile_strip(cls, precision: str) -> int:
        """Columns per strip of TILE: the ROWS strip, at most ``tile_strip_max_columns``."""
        return min(cls.rows_strip(precision), cls.tile_strip_max_columns)

    def _tile(self, plan: QPlan):
        return tile.geometry(plan.precision, plan.width, plan.legs, plan.response, self.tile_strip(plan.precision),
                             self._tile_rows(plan))

    def _tile_rows(self, plan: QPlan) -> int:
        """TILE's rows per launch for this plan (0: tile.ROWS_PER_LAUNCH)."""
        return self.tile_rows_per_launch or (self.tile_rows_with_response if plan.response else 0)

    def _scheme(self, plan: QPlan) -> str:
        forced = os.environ.get("GRAINSTRESS_WARP_SCHEME", "")
        if forced:
            if forced not in (SWEEP, REG, ROWS, TILE):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME: must be one of sweep, reg, rows, tile, got {forced!r}")
            if forced == TILE and (_emitter_features(plan) or not self._tile(plan)):
                raise ValueError(f"GRAINSTRESS_WARP_SCHEME = 'tile': this plan has no tile geometry (needs "
                                 f"width % {self.tile_strip(plan.precision)} == 0, no walls/pile/bias and a "
                                 f"window that fits in registers)")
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

    def _constants(self):
        p = self.plan
        c = self._depth_constants()
        c["xshift"] = wp.array(np.array([lattice.row_shift(p.legs, t) for t in range(p.height)], np.float64),
                               dtype=wp.float64, device=self.wp_device)
        return c

    def _rows_per_chunk(self, B: int) -> int:
        s = self.spec
        H = self.plan.height
        per_row = max(1, s.slots["n_row"]) * B * s.nstrips * 8
        state = 2 * B * s.width * s.precision.itemsize
        rc = max(1, max(self.stats_budget_bytes, state) // per_row)
        if not s.slots["n_row"]:
            rc = H   # no per-row sums to store: one launch sweeps every row (cut only by corr/pressure depths)
        return self._clamp_chunk(rc)

    def _state_shape(self, B: int) -> tuple:
        s = self.spec
        return (2, B, s.nstrips * s.strip) if s.strips else (2, s.width, B)

    def _add_buffers(self, b: dict):
        p, s, f64 = self.plan, self.spec, self._f64
        B, G, H, W = b["B"], b["G"], p.height, p.width
        b["rows"] = self._folds(f64, (b["rc"], max(1, s.slots["n_row"]), B), s.nstrips)
        nhd, nrd, ncd, L = len(self.hist_rows), len(self.resp_rows), len(self.corr_rows), p.corr_max_lag
        self._outputs(b, {"prof": (p.profile, (G, H, 1)), "cen": (p.response, (G, H, 1)),
                          "cen2": (p.response, (G, H, 1)), "out": (s.outflow, (G, H - 1, 2)),
                          "hu": (s.hist, (G, nhd, 1)), "resp": (bool(nrd), (G, nrd, W)),
                          "corr": (bool(ncd), (G, ncd, L + 2)),
                          "pres": (bool(self.pres_rows), (G, len(self.pres_rows), W))})

    # -- one batch --------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        s, c, dev = self.spec, self._const, self.wp_device
        self._phase()
        b, fbuf, nf = self._start(r0, r1)
        k = self.k                      # the batch's kernels (_start: without the fields past the first ones)
        B, S = b["B"], s.nstrips
        # the row kernels' depth tables and observer buffers, by the kernels' parameter names
        observed = dict(nominal=c["nominal"], xshift=c["xshift"], hist_idx=c["hist_idx"], resp_idx=c["resp_idx"],
                        nf=nf, rows=b["rows"][0], hub=b["hub"][0], counts=b["counts"], rbuf=b["rbuf"], fbuf=fbuf,
                        ncalls=b["ncalls"])

        top_dim = (B, S) if s.strips else (B, 1)
        wp.launch(k.top, dim=top_dim, device=dev,
                  inputs=launch.inputs(k.top, w=b["w"], g=b["g"], r0=r0, prm=self.prm, **observed))
        self._reduce_rows(b, 0, 1, top=True)
        self._corr(b, 0)
        self._press(b, 0)

        emit = self._record_rows(b, r0, observed) if s.scheme == ROWS else None
        for t, t1 in self._chunks(b["rc"], self.corr_rows + self.pres_rows):
            if s.scheme == TILE:
                self._tiles(b, r0, t, t1, observed)
            elif s.scheme != ROWS:
                wp.launch(k.sweep, dim=B, device=dev, block_dim=self.sweep_block_dim,
                          inputs=launch.inputs(k.sweep, w=b["w"], g=b["g"], r0=r0, t0=t, t1=t1, prm=self.prm,
                                               n_tiles=self._n_tiles, **observed))
            else:
                self._replay(emit, t, t1)
            self._phase("rows")
            self._reduce_rows(b, t, t1 - t)
            self._corr(b, t1)
            self._press(b, t1)
            self._phase("row reductions")
        return self._collect(b, r0, r1, fbuf, nf)

    def _tiles(self, b, r0: int, t: int, t1: int, observed: dict):
        """Rows t+1..t1 in launches of an odd number of rows, at most ``tile_rows`` (see :mod:`.tile`)."""
        k, ta = self.k, t
        while ta < t1:
            n = min(k.tile_rows, t1 - ta)
            if n % 2 == 0:
                n -= 1
            wp.launch(k.tiles, dim=(b["B"], self.spec.nstrips), device=self.wp_device,
                      inputs=launch.inputs(k.tiles, w=b["w"], g=b["g"], r0=r0, ta=ta, tb=ta + n, t0=t, prm=self.prm,
                                           **observed))
            ta += n

    # -- reductions (the row moments, a(x) and the folds: WarpHost) ---------------------
    def _press(self, b, row: int):
        """Copy w of a stored row at a pressure depth into ``pbuf`` (float64, as the reference)."""
        d = row + 1
        if d in self.pres_rows:
            wp.launch(self.k.press, dim=(b["B"], self.plan.width), device=self.wp_device,
                      inputs=launch.inputs(self.k.press, w=b["w"], par=row % 2, pd=self.pres_rows.index(d),
                                           pbuf=b["pbuf"]))

    def _collect(self, b, r0: int, r1: int, fbuf, nf: int) -> BatchResult:
        p, s = self.plan, self.spec
        B, G, W, L = b["B"], b["G"], p.width, p.corr_max_lag
        if s.hist:
            self._reduce_hist(b)
        self._reduce_depths(b, ("resp", "corr", "pres"))
        self._phase("depth reductions")
        host, counts, calls = self._download(b)
        self._phase("download")
        table = {}   # key -> Moments / counts with a leading granule axis
        add = self._adder(host, B, G, table)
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
        out = self._result(b, r0, r1, table, fbuf, nf, calls)
        self._phase("assembly")
        return out


def _emitter_features(plan: QPlan) -> list[str]:
    """The section 2.5 effects of ``plan`` compiled into the row emission (SWEEP and ROWS only)."""
    return [n for n, on in (("reflecting walls", plan.boundary == "reflecting"), ("sandpile", bool(plan.pile_c)),
                            ("Edwards bias", bool(plan.bias_v0))) if on]
