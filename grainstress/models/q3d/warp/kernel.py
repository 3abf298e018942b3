"""The 2+1-D q-model on NVIDIA Warp: ``Q3Kernel(plan, device="cpu" | "cuda")``.

Same contract as :class:`grainstress.models.q3d.numpy.Q3Kernel` (the reference): ``run_batch``
returns granule summaries with the keys, shapes and meaning of
:mod:`grainstress.backends.numpy.observe_layers`.  The kernels (:mod:`.kernels`) emit one row per
launch; per row the host launches ``row[c]`` (c = t % period) and, at the depths that need them,
the correlation lags (:func:`grainstress.backends.warp.layers.lag_kernel`).  Per-thread sums of a
chunk of rows are folded on the device in a fixed order (:meth:`WarpHost._fold`), copied to the
host (a few numbers per realisation and row) and turned into granule moments there
(:mod:`grainstress.observables.layer_summaries`); the response rows are reduced on the device
(two-pass per granule, :data:`grainstress.backends.warp.reduce.twopass3`, and the annulus means,
:data:`grainstress.backends.warp.layers.radial`).

Device memory of a batch of B realisations (:func:`device_bytes`): the state, 2 layers × channels
× W² × itemsize per realisation (channels: 2 with a response), the response rows (8·W² per response
depth), the correlation lag sums (8·W·(lags + 1) per correlation depth) and the per-thread row sums
(8·slots·threads per row of a chunk); 1024 × 1024 layers in float64 with a response at three
depths take 56 MiB per realisation, 1.8 GiB for a granule of 32.
"""

import numpy as np
import warp as wp

from grainstress.backends.contract import BatchResult
from grainstress.backends.warp import layers, reduce
from grainstress.backends.warp.host import WarpHost
from grainstress.backends.warp.launch import inputs
from grainstress.formulae.lattice3d import ROW_PERIOD
from grainstress.observables import radial
from grainstress.observables.granules import n_granules
from grainstress.observables.layer_summaries import lag_pairs, layer_granules
from grainstress.models.q3d.plan import Q3Plan
from grainstress.models.q3d.warp import kernels
from grainstress.models.q3d.warp.spec import SEGMENT, make_params, make_spec
from grainstress.formulae import lattice3d
from grainstress.formulae.bind import bind_modules

_L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})


def device_bytes(plan: Q3Plan, spec, B: int, rows_per_chunk: int) -> int:
    """Bytes of the device buffers of a batch of B realisations (the module docstring's list)."""
    W2, item = plan.width * plan.width, plan.precision.itemsize
    ch = 2 if plan.response else 1
    nlag = len(radial.lag_vectors(plan.lattice, plan.corr_max_lag)[0]) + 1 if plan.corr_depths else 0
    G = n_granules(B)
    state = 2 * ch * B * W2 * item
    resp = 8 * B * W2 * len(plan.response_depths) + 2 * 8 * G * W2 * len(plan.response_depths)
    corr = 8 * B * plan.width * nlag * len(plan.corr_depths)
    rows = 8 * 2 * rows_per_chunk * max(1, spec.slots["n_row"]) * B * spec.threads   # the sums and one fold level
    hist = 8 * 2 * 2 * len(plan.hist_depths) * B * spec.threads + 8 * G * len(plan.hist_depths) * (plan.hist_bins + 2)
    return state + resp + corr + rows + hist + 8 * B * spec.threads


class Q3Kernel(WarpHost):
    """Warp 2+1-D q-model kernel specialised on a :class:`Q3Plan` (kernels cached on its spec)."""

    strip_calls = None              # Philox blocks per strip; None: STRIP_CALLS[precision] (tests lower it)
    segment = SEGMENT               # lines per thread
    prefetch = None                 # load the next line's parents during this line's work; None: spec.prefetch_pays

    def __init__(self, plan: Q3Plan, device: str = "cpu"):
        self._open(plan, device)
        K = plan.precision.columns_per_call
        if plan.width % K:
            raise ValueError(f"silo.width: the warp kernel of model.kind = 'q3d' needs a multiple of {K} in "
                             f"{plan.precision}, got {plan.width}; use run.backend = 'numpy' or 'taichi'")
        self.spec = make_spec(plan, self.strip_calls, self.segment, self.prefetch)
        self.k = kernels.build(self.spec)
        self.prm = make_params(plan)
        self.batch_budget_bytes = self._budget()
        self.hist_rows = sorted(set(plan.hist_depths))
        self.resp_rows = sorted(set(plan.response_depths))
        self.corr_rows = sorted(set(plan.corr_depths))
        dev = self.wp_device
        if self.corr_rows:
            di, dj, _ = radial.lag_vectors(plan.lattice, plan.corr_max_lag)
            self._lag = (wp.array(di.astype(np.int32), dtype=wp.int32, device=dev),
                         wp.array(dj.astype(np.int32), dtype=wp.int32, device=dev), len(di))
        if self.resp_rows:
            self._csr = _response_csr(plan, self.resp_rows, dev)
        self._bufs = None

    def _shift(self, t: int) -> float:
        return float(_L.layer_shift(self.spec.code, t))

    # -- buffers --------------------------------------------------------------------
    def _rows_per_chunk(self, B: int) -> int:
        s = self.spec
        per_row = max(1, s.slots["n_row"]) * B * s.threads * 8
        return int(max(1, min(self.plan.height, self.stats_budget_bytes // per_row,
                              self.max_rows_per_chunk or self.plan.height)))

    def _buffers(self, B: int) -> dict:
        if self._bufs is not None and self._bufs["B"] == B:
            return self._bufs
        p, s, dev, f64 = self.plan, self.spec, self.wp_device, self._f64
        real = wp.float32 if p.precision == "float32" else wp.float64
        W2, T, G = p.width * p.width, s.threads, n_granules(B)
        nhd, nrd, ncd = len(self.hist_rows), len(self.resp_rows), len(self.corr_rows)
        rc = self._rows_per_chunk(B)
        state = lambda on: [wp.zeros((B, W2) if on else (1, 1), dtype=real, device=dev) for _ in range(2)]  # noqa: E731
        b = {"B": B, "G": G, "rc": rc, "w": state(True), "g": state(p.response),
             "rows": self._folds(f64, (rc, max(1, s.slots["n_row"]), B), T),
             "hub": self._folds(f64, (nhd, 2, B), T) if s.hist else [f64(1, 1, 1, 1)],
             "counts": wp.zeros((G, nhd, p.hist_bins + 2) if s.hist else (1, 1, 1), dtype=wp.int64, device=dev),
             "rbuf": f64(nrd, W2, B) if nrd else f64(1, 1, 1),
             "ncalls": wp.zeros((B, T), dtype=wp.int64, device=dev)}
        if nrd:
            b["resp"] = (f64(G, nrd, W2), f64(G, nrd, W2))
            b["radial"] = f64(nrd, p.response_radii, B)
        if ncd:
            b["lags"] = self._folds(f64, (ncd, self._lag[2] + 1, B), p.width)
        self._bufs = b
        return b

    # -- one batch ------------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, s, k, dev = self.plan, self.spec, self.k, self.wp_device
        B = r1 - r0
        b = self._buffers(B)
        b["counts"].zero_()
        b["ncalls"].zero_()
        H, rc = p.height, b["rc"]
        n_row = s.slots["n_row"]
        sums = np.zeros((n_row, H, B)) if n_row else None
        dim = (B, s.nsegments, s.nstrips)
        mid = p.nominal_means
        common = lambda d: dict(hd=self.hist_rows.index(d) if d in self.hist_rows else -1,  # noqa: E731
                                rd=self.resp_rows.index(d) if d in self.resp_rows else -1,
                                rows=b["rows"][0], hub=b["hub"][0], counts=b["counts"], rbuf=b["rbuf"],
                                ncalls=b["ncalls"])
        wp.launch(k.top, dim=dim, device=dev,
                  inputs=inputs(k.top, wa=b["w"][0], ga=b["g"][0], r0=r0, prm=self.prm, mu=mid[0],
                                s1=self._shift(0), **common(1)))
        c0 = 0                                  # first row of the chunk in b["rows"]
        self._after_row(b, 0)
        for t in range(H - 1):
            d = t + 2                           # the depth of the child row
            if d - 1 - c0 >= rc:                # the chunk is full: fold it, start the next
                self._fold_chunk(b, c0, rc, sums)
                c0 = d - 1
            kern = k.rows[k.kernel_of_class[t % ROW_PERIOD[p.lattice]]]
            par = t % 2
            wp.launch(kern, dim=dim, device=dev,
                      inputs=inputs(kern, wa=b["w"][par], wb=b["w"][1 - par], ga=b["g"][par], gb=b["g"][1 - par],
                                    r0=r0, t=t, tl=d - 1 - c0, prm=self.prm, mu=mid[d - 1],
                                    s1=self._shift(t + 1), **common(d)))
            self._after_row(b, t + 1)
        self._fold_chunk(b, c0, H - c0, sums)
        return self._collect(b, r0, r1, sums)

    def _after_row(self, b, row: int):
        """The correlation lags of a stored row at a correlation depth."""
        d = row + 1
        if d in self.corr_rows:
            di, dj, n = self._lag
            wp.launch(self.k.lags, dim=(b["B"], n + 1, self.plan.width), device=self.wp_device,
                      inputs=inputs(self.k.lags, w=b["w"][row % 2], mu=self.plan.nominal_means[row], di=di, dj=dj,
                                    nlag=n, cd=self.corr_rows.index(d), out=b["lags"][0]))

    def _fold_chunk(self, b, c0: int, n: int, sums):
        """Fold the per-thread row sums of rows c0..c0+n-1 to one per realisation, into ``sums``."""
        if sums is None or n <= 0:
            return
        folded = self._fold(b["rows"], n).numpy()                 # (rc, slots, B, 1)
        sums[:, c0:c0 + n, :] = np.moveaxis(folded[:n, :sums.shape[0], :, 0], 1, 0)

    def _collect(self, b, r0: int, r1: int, sums) -> BatchResult:
        p, s, dev, B = self.plan, self.spec, self.wp_device, b["B"]
        sl = s.slots
        kw = {}
        if p.profile:
            kw["profile"] = sums[[sl["S1"], sl["S2"]]]
        if p.response:
            kw["centroid"] = sums[[sl["CX"], sl["CY"]]]
        if s.hist:
            kw["hist_sums"] = np.moveaxis(self._fold(b["hub"], len(self.hist_rows)).numpy()[:, :, :, 0], 1, 0)
            kw["hist_counts"] = b["counts"].numpy().copy()
        if self.resp_rows:
            wp.launch(reduce.twopass3, dim=(len(self.resp_rows), p.width * p.width, b["G"]), device=dev,
                      inputs=inputs(reduce.twopass3, X=b["rbuf"], nb=B, mean=b["resp"][0], m2=b["resp"][1]))
            sites, off = self._csr
            wp.launch(layers.radial, dim=(len(self.resp_rows), p.response_radii, B), device=dev,
                      inputs=inputs(layers.radial, rbuf=b["rbuf"], sites=sites, off=off, out=b["radial"]))
            order = [self.resp_rows.index(d) for d in p.response_depths]
            shape = (b["G"], len(order), p.width, p.width)
            kw["response"] = tuple(x.numpy()[:, order].reshape(shape).copy() for x in b["resp"])
            kw["response_radial"] = b["radial"].numpy()[order].copy()
        if self.corr_rows:
            a = self._fold(b["lags"], len(self.corr_rows)).numpy()[..., 0]       # (ncd, lags + 1, B)
            a = a / np.concatenate([lag_pairs(p), [float(p.width * p.width)]])[None, :, None]
            kw["corr"] = a[[self.corr_rows.index(d) for d in p.corr_depths]]
        calls = int(b["ncalls"].numpy().sum())
        self.rng_calls += calls
        samples = {}
        if p.response_samples and r0 < p.response_samples:
            rb = self._first_realisations(b["rbuf"], min(r1, p.response_samples) - r0)
            for r in range(r0, min(r1, p.response_samples)):
                samples[r] = np.stack([rb[self.resp_rows.index(d), :, r - r0].reshape(p.width, p.width)
                                       for d in p.response_depths])
        res = BatchResult(r0, r1, layer_granules(p, B, **kw), samples)
        res.rng_calls = calls
        return res


def _response_csr(plan: Q3Plan, depths, dev):
    """(sites, off) int32 arrays: per response depth, the grains of each annulus in increasing index."""
    nb = plan.response_radii
    src = (plan.response_source, plan.response_source_y)
    sites, offs = [], []
    for d in depths:
        k = radial.response_bins(plan.lattice, plan.width, d - 1, src, plan.periodic).ravel()
        idx = np.flatnonzero(k >= 0)
        order = idx[np.argsort(k[idx], kind="stable")]
        sites.append(np.concatenate([order, np.zeros(k.size - order.size, np.int64)]))
        offs.append(np.concatenate([[0], np.cumsum(radial.bin_counts(k, nb))]))
    return (wp.array(np.asarray(sites, np.int32), dtype=wp.int32, device=dev),
            wp.array(np.asarray(offs, np.int32), dtype=wp.int32, device=dev))


__all__ = ["Q3Kernel", "device_bytes"]
