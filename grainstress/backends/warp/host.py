"""Host-side scheduling shared by the Warp q-model (:class:`.qmodel.QKernel`) and tensorial
(:class:`.tensorial.TKernel`) kernels: device set-up, depth indices, buffers, the
fixed-order folds and granule reductions, and the assembly of a ``BatchResult``.

A subclass sets ``state`` (the key of the state buffer, whose loaded channel ``corr``
reads), ``profile_slots``, ``outflow_slots`` and ``hist_slots`` (which accumulator slots
the shared reductions turn into which outputs); it provides ``spec``, ``k`` (the compiled
kernels), ``_rows_per_chunk``, ``_state_shape`` and ``_add_buffers`` (its state layout and
own buffers), and ``_row_extras`` (its own per-row reductions, launched between the
centroid and the outflow ones).
"""

import dataclasses
import os

import numpy as np
import warp as wp

from grainstress.observables.granules import n_granules
from grainstress.observables.moments import GRANULE, Moments
from grainstress.backends.contract import MAX_FIELDS
from grainstress.backends.contract import BatchResult
from grainstress.backends.warp import launch, reduce
from grainstress.backends.warp.premerge import Pending, Premerger

DEVICES = ("cpu", "cuda")


class WarpHost:
    """What QKernel and TKernel schedule alike (see the module docstring for the subclass hooks)."""

    backend = "warp"
    sweep_max_width = 1024          # SWEEP up to this width, ROWS beyond
    # threads per block of the one-thread-per-realisation launches (SWEEP, REG): Warp's default;
    # benchmarks/probe.py measures the others on the GPU
    sweep_block_dim = 256
    stats_budget_bytes = 16 << 20   # per-chunk partial sums (at least; see _rows_per_chunk)
    max_rows_per_chunk = None       # tests lower it to exercise chunking
    state = "w"                     # key of the state buffer (``corr`` reads its loaded channel)
    # set to a dict to time the phases of run_batch (benchmarks/effects.py --phases): each phase ends with a
    # device synchronisation, so the times are the device's, at the cost of the overlap between phases
    phase_times = None
    # a runner's :class:`grainstress.backends.contract.Premerge` request: the batch's granule summaries are
    # merged on the device in the merge tree's order and only the nodes come back (``BatchResult.nodes``)
    premerge = None

    @property
    def overlap(self) -> bool:
        """run_batch may run on a thread of its own (the runner's prefetch: runners/overlap.py), on the CPU and
        on CUDA (Warp's launches from the second thread keep the bits: tests/runners/test_premerge_overlap.py
        on an H100, benchmarks/RESULTS.md §0, tenth session); ``GRAINSTRESS_OVERLAP=0`` keeps one thread."""
        return os.environ.get("GRAINSTRESS_OVERLAP", "1") != "0"

    _k_plain = None                 # the kernels of the spec without fields (_batch_kernels)
    profile_slots = (("prof", "S1", "S2", "nominal"),)   # output, shifted-sum slots, shift constant
    outflow_slots = (("out", ("LL", "LR")),)             # output, (left, right) slots
    hist_slots = (("hu", 0, "ones"),)                    # output, first hub slot, shift constant

    # -- set-up ---------------------------------------------------------------
    def _open(self, plan, device: str):
        """Check the device, quieten and initialise Warp, and set the attributes every kernel has."""
        if device not in DEVICES:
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

    def _budget(self) -> int:
        if self.device == "cuda":
            free = getattr(self.wp_device, "free_memory", 8 << 30)
            return int(min(4 << 30, 0.4 * free))
        return 128 << 20

    def _depth_constants(self) -> dict:
        """The observed depths (row order, as the reference stacks them) and the constants every kernel reads:
        ``nominal`` <w>_d per row, ``hist_idx``/``resp_idx`` (row -> depth index or -1), ``ones`` (hist shift)."""
        p, dev = self.plan, self.wp_device
        self.hist_rows = sorted(set(p.hist_depths))
        self.resp_rows = sorted(set(p.response_depths))
        self.corr_rows = sorted(set(p.corr_depths))
        self.pres_rows = sorted(set(p.pressure_depths))
        return {
            "nominal": wp.array(np.asarray(p.nominal_means, np.float64), dtype=wp.float64, device=dev),
            "hist_idx": self._depth_index(self.hist_rows),
            "resp_idx": self._depth_index(self.resp_rows),
            "ones": wp.array(np.ones(max(1, len(self.hist_rows))), dtype=wp.float64, device=dev),
        }

    def _depth_index(self, depths):
        """(height,) int32: the index of row d - 1 in ``depths``, -1 for rows not there."""
        idx = np.full(self.plan.height, -1, np.int32)
        for i, d in enumerate(depths):
            idx[d - 1] = i
        return wp.array(idx, dtype=wp.int32, device=self.wp_device)

    def _clamp_chunk(self, rc: int) -> int:
        """Rows per chunk: at most ``max_rows_per_chunk`` (when set) and the H - 1 rows below the top."""
        if self.max_rows_per_chunk:
            rc = min(rc, self.max_rows_per_chunk)
        return int(max(1, min(rc, self.plan.height - 1)))

    def _f64(self, *shape):
        return wp.zeros(shape, dtype=wp.float64, device=self.wp_device)

    def _buffers(self, B: int) -> dict:
        """The device buffers of a batch of B realisations (kept while the batch size stays the same): the
        state (``state`` and the response ``g``, of ``_state_shape``), the histogram sums and counts, the
        per-depth rows, the Philox call counts, then the subclass's own (``_add_buffers``)."""
        if self._bufs is not None and self._bufs["B"] == B:
            return self._bufs
        p, s, dev, f64 = self.plan, self.spec, self.wp_device, self._f64
        real = wp.float32 if p.precision.single else wp.float64
        G, W, S, L = n_granules(B), p.width, s.nstrips, p.corr_max_lag
        shape = self._state_shape(B)
        one3, one4 = (1, 1, 1), (1, 1, 1, 1)
        nhd, nrd, ncd, npd = len(self.hist_rows), len(self.resp_rows), len(self.corr_rows), len(self.pres_rows)
        b = {
            "B": B, "G": G, "rc": self._rows_per_chunk(B),
            self.state: wp.zeros(shape, dtype=real, device=dev),
            "g": wp.zeros(self._response_shape(B) if p.response else (1,) * len(shape), dtype=real, device=dev),
            "hub": self._folds(f64, (nhd, len(s.HIST_SLOTS), B), S) if s.hist else [f64(*one4)],
            "counts": wp.zeros((G, nhd, p.hist_bins + 2) if s.hist else one3, dtype=wp.int64, device=dev),
            "rbuf": f64(nrd, W, B) if nrd else f64(*one3),
            "cbuf": f64(ncd, L + 2, B) if ncd else f64(*one3),
            "pbuf": f64(npd, W, B) if npd else f64(*one3),
            "ncalls": wp.zeros((B, S), dtype=wp.int64, device=dev),
        }
        self._add_buffers(b)
        self._bufs = b
        return b

    def _compile(self, build):
        """The spec's kernels, ``build(spec)`` (the model's module builder, kept for :meth:`_batch_kernels`):
        ``self.k``, each batch's kernels (set again by :meth:`_start`)."""
        self._build = build
        self.k = self._k_fields = build(self.spec)

    def _batch_kernels(self, nf: int):
        """The kernels of a batch that stores ``nf`` fields (see :meth:`_start`): ``_k_fields``, the spec's
        (:meth:`_compile`), or the spec's without fields, compiled once
        when a batch first needs them."""
        if nf or not self.spec.fields:
            return self._k_fields
        if self._k_plain is None:
            self._k_plain = self._build(dataclasses.replace(self.spec, fields=False))
        return self._k_plain

    def _response_shape(self, B: int) -> tuple:
        """The response channel's shape: the state's (a model whose state carries more, overrides it)."""
        return self._state_shape(B)

    def _phase(self, name: str = ""):
        """With ``phase_times`` a dict: synchronise, add the seconds since the last mark to phase ``name``
        (no name: start the clock)."""
        if self.phase_times is None:
            return
        import time

        wp.synchronize_device(self.wp_device)
        now = time.perf_counter()
        if name:
            self.phase_times[name] = self.phase_times.get(name, 0.0) + now - self._phase_t
        self._phase_t = now

    def _start(self, r0: int, r1: int):
        """``(b, fbuf, nf)``: the buffers of batch [r0, r1) with their counters zeroed, and its fields.

        Also sets ``self.k`` to the batch's kernels: a batch that stores no field (every batch past the
        first ``MAX_FIELDS`` realisations) runs the spec without ``fields``, which observes every row
        only for the fields and holds their buffer's address (the same sums: the fields change no slot)."""
        b = self._buffers(r1 - r0)
        fbuf, nf = self._fields(r0, r1)
        self.k = self._batch_kernels(nf)
        b["counts"].zero_()
        b["ncalls"].zero_()
        return b, fbuf, nf

    def _outputs(self, b: dict, want: dict):
        """Per-granule (mean, M2) outputs, only for the observables the plan asks for: key -> (on, shape)."""
        b["outputs"] = [key for key, (on, _) in want.items() if on]
        for key in b["outputs"]:
            b[key] = (self._f64(*want[key][1]), self._f64(*want[key][1]))

    def _fields(self, r0: int, r1: int):
        """``(fbuf, nf)``: the full fields of the batch's first realisations (below MAX_FIELDS)."""
        p, dev = self.plan, self.wp_device
        nf = max(0, min(r1, MAX_FIELDS) - r0) if p.fields else 0
        fbuf = (wp.zeros((nf, 2 if p.response else 1, p.height, p.width), dtype=wp.float64, device=dev)
                if nf else wp.zeros((1, 1, 1, 1), dtype=wp.float64, device=dev))
        return fbuf, nf

    def _chunks(self, rc: int, cut_depths):
        """``(t, t1)``: the chunks of rows t+1..t1 below the top, at most ``rc`` rows, cut at ``cut_depths``
        (the rows stored for a(x) or the pressure must be complete at the end of a chunk)."""
        H = self.plan.height
        cuts = [d - 1 for d in cut_depths if d > 1]
        t = 0
        while t < H - 1:
            t1 = min(H - 1, t + rc, min([x for x in cuts if x > t], default=H))
            yield t, t1
            t = t1

    def _record_rows(self, b, r0: int, observed: dict):
        """The ``ROWS`` scheme's ``emit`` launch, recorded: each row replays it with only the row changed
        (a few microseconds of Python per row); ``observed``: its observer arguments by name."""
        return wp.launch(self.k.emit, dim=(b["B"], self.spec.nstrips), device=self.wp_device, record_cmd=True,
                         inputs=launch.inputs(self.k.emit, **{self.state: b[self.state]}, g=b["g"], r0=r0, t=0,
                                              t0=0, prm=self.prm, **observed))

    @staticmethod
    def _replay(emit, t: int, t1: int, after_row=None):
        """Rows t+1..t1 of the ``ROWS`` scheme from the recorded ``emit``; ``after_row(t, tt)`` (if given)
        runs after the launch of row tt + 1."""
        emit.set_param_by_name("t0", t)
        for tt in range(t, t1):
            emit.set_param_by_name("t", tt)
            emit.launch()
            if after_row is not None:
                after_row(t, tt)

    # -- folds and reductions -------------------------------------------------------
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
            wp.launch(reduce.fold, dim=(n,) + tuple(y.shape[1:]), inputs=launch.inputs(reduce.fold, X=x, Y=y),
                      device=self.wp_device)
        return levels[-1]

    def _reduce_rows(self, b, t: int, n: int, top: bool = False):
        """Granule moments of the chunk's rows: children t+1..t+n (row 0 for the top), parents t.. (outflow)."""
        p, s, dev, c = self.plan, self.spec, self.wp_device, self._const
        sl, G, B, W = s.slots, b["G"], b["B"], p.width
        if not sl["n_row"]:
            return
        rows = self._fold(b["rows"], n)
        assert rows.shape[3] == 1   # folded to one strip (reduce.twopass4x2 reads strip 0 only)
        first = 0 if top else t + 1
        if s.profile:
            for key, s1, s2, shift in self.profile_slots:
                wp.launch(reduce.shifted, dim=(n, G), device=dev,
                          inputs=launch.inputs(reduce.shifted, X=rows, a1=sl[s1], a2=sl[s2], shift=c[shift],
                                               t_off=first, sites=W, nb=B, mean=b[key][0], m2=b[key][1], col=0))
        if s.response:
            # the centroid and its square from one read of the CX sums (twopass4x2: twopass4's bits)
            wp.launch(reduce.twopass4x2, dim=(n, G), device=dev,
                      inputs=launch.inputs(reduce.twopass4x2, X=rows, a0=sl["CX"], sq0=0, a1=sl["CX"], sq1=1,
                                           t_off=first, nb=B, mean0=b["cen"][0], m20=b["cen"][1], col0=0,
                                           mean1=b["cen2"][0], m21=b["cen2"][1], col1=0))
        self._row_extras(b, first, n)
        if s.outflow and not top:
            for key, (left, right) in self.outflow_slots:
                wp.launch(reduce.twopass4x2, dim=(n, G), device=dev,
                          inputs=launch.inputs(reduce.twopass4x2, X=rows, a0=sl[left], sq0=0, a1=sl[right], sq1=0,
                                               t_off=t, nb=B, mean0=b[key][0], m20=b[key][1], col0=0,
                                               mean1=b[key][0], m21=b[key][1], col1=1))

    def _row_extras(self, b, first: int, n: int):
        """A subclass's own granule moments of the chunk's rows (none here)."""

    def _corr(self, b, row: int):
        """a(x) of the stored row ``row`` when its depth is a correlation depth (``cbuf``)."""
        d = row + 1
        if d not in self.corr_rows:
            return
        p = self.plan
        wp.launch(self.k.corr, dim=(b["B"], p.corr_max_lag + 2), device=self.wp_device,
                  inputs=launch.inputs(self.k.corr, w=b[self.state], par=row % 2, mu=p.nominal_means[row],
                                       cd=self.corr_rows.index(d), max_lag=p.corr_max_lag, cbuf=b["cbuf"],
                                       width=float(p.width)))

    def _reduce_hist(self, b):
        """Granule moments of the per-depth histogram sums (``hist_slots``)."""
        G, B, nhd, c = b["G"], b["B"], len(self.hist_rows), self._const
        hub = self._fold(b["hub"], nhd)
        for key, a, shift in self.hist_slots:
            wp.launch(reduce.shifted, dim=(nhd, G), device=self.wp_device,
                      inputs=launch.inputs(reduce.shifted, X=hub, a1=a, a2=a + 1, shift=c[shift], t_off=0,
                                           sites=self.plan.width, nb=B, mean=b[key][0], m2=b[key][1], col=0))

    def _reduce_depths(self, b, keys):
        """Granule moments (two-pass, over realisations) of the per-depth rows: output key -> its buffer."""
        W, L = self.plan.width, self.plan.corr_max_lag
        of = {"resp": ("rbuf", self.resp_rows, W), "resps": ("rsbuf", self.resp_rows, W),
              "pres": ("pbuf", self.pres_rows, W), "corr": ("cbuf", self.corr_rows, L + 2)}
        for key in keys:
            buf, depths, cols = of[key]
            if depths:
                wp.launch(reduce.twopass3, dim=(len(depths), cols, b["G"]), device=self.wp_device,
                          inputs=launch.inputs(reduce.twopass3, X=b[buf], nb=b["B"], mean=b[key][0], m2=b[key][1]))

    # -- the batch's result ------------------------------------------------------------
    def _download(self, b):
        """``(host, counts, calls)``: one host copy per output array (device buffers are reused by the next
        batch), the histogram counts and the batch's Philox calls (added to ``rng_calls``)."""
        if self.premerge is not None:     # nothing leaves the device yet: _result pre-merges the table
            calls = int(b["ncalls"].numpy().sum())
            self.rng_calls += calls
            return _OnDevice(b), (b["counts"] if self.spec.hist else None), calls
        arrays = {(key, i): b[key][i] for key in b["outputs"] for i in (0, 1)}
        if self.spec.hist:
            arrays["counts"] = b["counts"]
        got = self._to_host(b, arrays)
        host = {key: (got[key, 0], got[key, 1]) for key in b["outputs"]}
        counts = got["counts"] if self.spec.hist else None
        calls = int(b["ncalls"].numpy().sum())
        self.rng_calls += calls
        return host, counts, calls

    def _to_host(self, b, arrays: dict) -> dict:
        """{name: a NumPy copy of device array} that later batches do not overwrite.

        On the CPU device ``numpy()`` is a view of the buffer, hence one copy.  On CUDA ``numpy()``
        would allocate pageable host memory, copy into it through the driver's staging buffer, and
        the copy after it would allocate and fill a second time: the per-row outputs are
        2 · granules · rows float64 per observable (128 MiB for the profile of 262144 x 1024), so
        that was two fresh 128 MiB allocations (page faults) per batch.  Instead each array is
        copied into a pinned host buffer kept with the batch buffers (DMA at the link's speed,
        no page faults after the first batch), then once into fresh memory.
        """
        if not self.wp_device.is_cuda:
            return {name: a.numpy().copy() for name, a in arrays.items()}
        pin = b.setdefault("pinned", {})
        for name, a in arrays.items():
            if name not in pin:
                pin[name] = wp.empty(a.shape, dtype=a.dtype, device="cpu", pinned=True)
            wp.copy(pin[name], a)
        wp.synchronize_device(self.wp_device)   # copies into pinned memory may be asynchronous
        return {name: np.array(pin[name].numpy()) for name in arrays}

    def _first_realisations(self, buf, n: int) -> np.ndarray:
        """``buf[:, :, :n]`` on the host: the first n realisations (the last axis) of a per-realisation device
        buffer, the response samples' rows.  On CUDA only those columns cross (a strided slice cloned on the
        device): the whole rbuf is response depths x sites x batch float64, 0.8 GB for 4 depths of 1024
        columns at 25344 realisations, of which 3 samples are kept."""
        view = buf[:, :, 0:n]
        if self.wp_device.is_cuda:
            return wp.clone(view).numpy()
        return view.numpy()

    @staticmethod
    def _adder(host, B: int, G: int, table: dict):
        """``add(key, src, per, sel)``: table[key] = the Moments (leading granule axis) of output ``src``[sel],
        ``per`` sites per realisation."""
        if isinstance(host, _OnDevice):
            def pending(key, src, per, sel=np.s_[...]):
                table[key] = Pending(host.b[src][0], host.b[src][1], per, sel)

            return pending
        sizes = np.array([min(GRANULE, B - GRANULE * i) for i in range(G)], np.int64)

        def add(key, src, per, sel=np.s_[...]):
            mean, m2 = host[src][0][sel], host[src][1][sel]
            n = np.broadcast_to((sizes * per).reshape((G,) + (1,) * (mean.ndim - 1)), mean.shape)
            table[key] = Moments(n, mean, m2)

        return add

    def _result(self, b, r0: int, r1: int, table: dict, fbuf, nf: int, calls: int) -> BatchResult:
        """The BatchResult: stacked summaries ``table`` (the runner's MergeTree merges them level by level),
        the response samples of the first realisations and the stored fields."""
        p, W = self.plan, self.plan.width
        samples, fields = {}, {}
        ns = max(0, min(r1, p.response_samples) - r0)
        if p.response and ns > 0:
            rb = self._first_realisations(b["rbuf"], ns) if self.resp_rows else None
            for j in range(ns):
                smp = np.zeros((len(p.response_depths), W))
                for u, dep in enumerate(self.resp_rows):
                    smp[p.response_depths.index(dep)] = rb[u, :, j]
                samples[r0 + j] = smp
        if nf:
            self._phase("assembly")
            # a CUDA array's numpy() is already a host copy; a CPU array's is a view of the Warp buffer
            fb = fbuf.numpy() if self.wp_device.is_cuda else fbuf.numpy().copy()
            for j in range(nf):
                fields[r0 + j] = fb[j]
            self._phase("fields")
        if self.premerge is not None:
            if getattr(self, "_premerger", None) is None:
                self._premerger = Premerger(self.wp_device)
            nodes, std = self._premerger.run(table, r0, b["B"], b["G"], self.premerge)
            res = BatchResult(r0, r1, None, samples, fields, nodes=nodes, std_max=std)
        else:
            res = BatchResult(r0, r1, table, samples, fields)
        res.rng_calls = calls
        return res


class _OnDevice:
    """``_download``'s stand-in for the host copies when the batch is pre-merged on the device."""

    def __init__(self, b):
        self.b = b


__all__ = ["WarpHost", "DEVICES"]
