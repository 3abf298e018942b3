"""The characteristics network (section ``numerics``) on NVIDIA Warp: ``CKernel(plan, device="cpu" | "cuda")``.

Same contract as :class:`grainstress.models.characteristics.numpy.CKernel`
(the reference): ``run_batch(r0, r1)`` returns a ``BatchResult`` whose
granule summaries have the keys, shapes and meaning of the reference's
``CharObservers``.

Parallelism (kernels in :mod:`.kernels`; every launch names its arguments, :func:`grainstress.backends.warp.launch.inputs`):

* the generation step is data-parallel over (point, realisation): child i
  reads its two parents, so it is a pure gather, with no race;
* the speeds are drawn by one thread per (block of K points, realisation),
  one Philox call per block (the word allocation of
  :mod:`grainstress.formulae.uniform`, stream ``STREAM_SPEED``);
* the restart's deposit is a scatter (each old point adds to two sites).  It
  is parallelised in gather form over (site, realisation): site j scans, in
  increasing order, the window of old points that can reach it (from the
  per-realisation range of d = floor ξ) and adds the part each deposits on
  it.  Float atomics would make the sums depend on thread order; the gather
  makes them the same bits on every run, device and batch size, and the same
  order as the NumPy reference;
* statistics are per realisation (one thread loops over the points in order)
  and merged into granule moments on the host in realisation order;
* the sandpile (``CPlan.pile_c``) is compiled into ``top`` and ``step`` only
  for a pile scene: each child tests its own place, in float64, as the
  reference's ``pile_inside``; the pressure profile is binned as the response.

Statistics of the site moments (profile, hist_u): the kernel stores each
realisation's sum S_r and centred M2_r over its W points; the host merges
them into the granule's moments, mean = ΣS_r/(nW), M2 = ΣM2_r + W·Σ(S_r/W -
mean)² (Chan et al.).  The reference reduces the granule's n·W values in
one two-pass sum, so the two agree to the rounding of those sums (~1e-15
relative), not bit for bit.  Counts, the binned response and the arching
fraction are the same bits.
"""
from __future__ import annotations


import numpy as np
import warp as wp

from grainstress.models.characteristics.plan import CPlan
from grainstress.observables.granules import granule_counts, granule_moments, n_granules, split_granules
from grainstress.observables.moments import GRANULE, Moments
from grainstress.backends.numpy.observe import RowObservers
from grainstress.backends.contract import BatchResult
from grainstress.backends.warp.launch import inputs
from grainstress.models.characteristics.warp import kernels as ck

_DEVICES = ("cpu", "cuda")
_STATE = ("xi", "eta", "fx", "ft", "gx", "gt")      # one generation's arrays, as the kernels name them


def _named(state: list, suffix: str = "") -> dict:
    """A generation's six arrays by their kernel names (``suffix`` "2": the generation written)."""
    return {f"{n}{suffix}": a for n, a in zip(_STATE, state)}


class CKernel:
    """Warp kernel of the characteristics network, specialised on a :class:`CPlan`."""

    backend = "warp"
    rows_per_chunk = 256        # generations whose per-realisation statistics are kept before merging

    def __init__(self, plan: CPlan, device: str = "cpu"):
        if device not in _DEVICES:
            raise ValueError(f"run.device: the warp backend runs on 'cpu' or 'cuda', got {device!r}")
        wp.init()
        if device == "cuda" and not wp.is_cuda_available():
            raise RuntimeError("run.device = 'cuda' but Warp finds no CUDA device")
        self.plan = plan
        self.device = device
        self.dev = wp.get_device(device)
        self.backend_version = wp.config.version
        self.real = plan.precision.numpy
        self.k = ck.build(plan.precision, plan.random, plan.response, plan.overload.kind, bool(plan.pile_c),
                          restart=plan.restart_spec)
        self.rng_calls = 0
        self.batch_budget_bytes = (int(min(4 << 30, 0.4 * getattr(self.dev, "free_memory", 8 << 30)))
                                   if device == "cuda" else 128 << 20)

    # -- buffers ----------------------------------------------------------------
    def _zeros(self, shape, dtype):
        return wp.zeros(shape, dtype=dtype, device=self.dev)

    def _state(self, B: int):
        p, W = self.plan, self.plan.width
        real = ck.REAL[p.precision]
        g = (W, B) if p.response else (1, 1)
        return [self._zeros((W, B), real), self._zeros((W, B), real), self._zeros((W, B), real),
                self._zeros((W, B), real), self._zeros(g, real), self._zeros(g, real)]

    # -- one batch ------------------------------------------------------------
    def run_batch(self, r0: int, r1: int) -> BatchResult:
        p, k, W = self.plan, self.k, self.plan.width
        B = r1 - r0
        real = ck.REAL[p.precision]
        rreal = self.real
        calls0 = self.rng_calls
        cur, nxt = self._state(B), self._state(B)
        c = self._zeros((W, B) if p.random else (1, 1), real)
        arch = self._zeros((W, B), wp.int32)
        d = self._zeros((W, B), wp.int32)
        frac = self._zeros((W, B), real)
        lohi = self._zeros((B, 2), wp.int32)
        rv = self._restart_buffers(B) if p.restart_spec is not None else None
        RC = max(1, min(self.rows_per_chunk, p.height))
        rows = self._zeros((len(ck.ROW_SLOTS), RC, B), wp.float64)
        hist_rows = list(p.hist_depths)
        nh = len(hist_rows)
        counts = self._zeros((max(nh, 1), p.hist_bins + 2 if nh else 1, B), wp.int32)
        hub = self._zeros((max(nh, 1), 2, B), wp.float64)
        resp_rows = list(p.response_depths) if p.response else []
        nr = len(resp_rows)
        rbuf = self._zeros((max(nr, 1), W if nr else 1, B), wp.float64)
        rxbuf = self._zeros((max(nr, 1), W if nr else 1, B), wp.float64)
        npd = len(p.pressure_depths)
        pbuf = self._zeros((max(npd, 1), W if npd else 1, B), wp.float64)
        geo = dict(pc=float(p.pile_c), cap=float(p.pile_cap), centre=float(p.pile_center))   # pile (float64)
        seed = wp.uint32(p.seed)
        ov = p.overload
        ov_add, ov_amp, ov_col = ov.added, ov.amplitude, ov.point_column
        wp.launch(k.top, dim=(W, B), device=self.dev,
                  inputs=inputs(k.top, **_named(cur), seed=seed, r0=r0, wg=rreal(p.grain_weight),
                                ov_add=rreal(ov_add), ov_amp=rreal(ov_amp), ov_col=ov_col, source=p.response_source,
                                W=W, tau0=float(p.tau0), **geo))
        if ov.random:
            self.rng_calls += 1
        obs = RowObservers(p, r0, r1)          # the accumulator and granule cutter of the reference
        pending = []                            # generations whose row statistics sit in ``rows``
        nblk = -(-W // k.K)
        c0, delta, tau0 = rreal(p.c0), rreal(p.delta), rreal(p.tau0)
        for n in range(p.height):
            self._observe(n, cur, arch, rows, len(pending), counts, hub, rbuf, rxbuf, pbuf)
            pending.append(n)
            if len(pending) == RC or n == p.height - 1:
                self._flush(obs, pending, rows, B)
                pending = []
            if n == p.height - 1:
                break
            if p.random:
                wp.launch(k.speeds, dim=(nblk, B), device=self.dev,
                          inputs=inputs(k.speeds, c=c, seed=seed, r0=r0, n=n, c0=c0, delta=delta, W=W))
                self.rng_calls += 1
            m = n + 1                                                  # the children's generation
            wp.launch(k.step, dim=(W, B), device=self.dev,
                      inputs=inputs(k.step, **_named(cur), c=c, **_named(nxt, "2"), arch=arch, c0=c0, tau0=tau0,
                                    wg=rreal(p.grain_weight), W=W, gen=m, half=(m // 2) % W, h=0.5 * (m % 2),
                                    tau0_64=float(p.tau0), **geo))
            cur, nxt = nxt, cur
            if p.restarts_at(n + 1) and p.restart_spec is None:
                wp.launch(k.cells, dim=(W, B), inputs=inputs(k.cells, xi=cur[0], d=d, f=frac), device=self.dev)
                wp.launch(k.window, dim=(B,), inputs=inputs(k.window, d=d, lohi=lohi, W=W), device=self.dev)
                old = {n: a for n, a in _named(cur).items() if n not in ("xi", "eta")}
                wp.launch(k.deposit, dim=(W, B), device=self.dev,
                          inputs=inputs(k.deposit, d=d, f=frac, lohi=lohi, **old, **_named(nxt, "2"), W=W))
                cur, nxt = nxt, cur
            elif p.restarts_at(n + 1):
                self._restart_variant(n + 1, cur, nxt, d, frac, lohi, rv)
                cur, nxt = nxt, cur
        self._finish(obs, counts, hub, rbuf, rxbuf, pbuf, B)
        res = BatchResult(r0, r1, _sorted_granules(obs), obs.samples, obs.fields)
        res.rng_calls = self.rng_calls - calls0
        return res

    def _restart_buffers(self, B: int) -> list:
        """Per realisation: restarts so far, restart now, the new lattice's phase and η (``k.due``)."""
        real = ck.REAL[self.plan.precision]
        return [self._zeros((B,), wp.int32), self._zeros((B,), wp.int32), self._zeros((B,), real),
                self._zeros((B,), real)]

    def _restart_variant(self, n: int, cur, nxt, d, frac, lohi, rv: list):
        """Generation n re-laid under ``plan.restart_spec`` from ``cur`` into ``nxt`` (the reference's
        ``restart_variant``); ``rv`` from :meth:`_restart_buffers`."""
        p, k, W = self.plan, self.k, self.plan.width
        B = rv[0].shape[0]
        per = dict(go=rv[1], phase=rv[2], eta_new=rv[3])
        wp.launch(k.due, dim=(B,), device=self.dev,
                  inputs=inputs(k.due, eta=cur[1], k=rv[0], **per, W=W, n=n, tau0=float(p.tau0),
                                t_d=float(p.restart_depth)))
        wp.launch(k.cells_v, dim=(W, B), device=self.dev,
                  inputs=inputs(k.cells_v, xi=cur[0], phase=rv[2], d=d, f=frac))
        wp.launch(k.window, dim=(B,), inputs=inputs(k.window, d=d, lohi=lohi, W=W), device=self.dev)
        nearest = p.restart_rule == "nearest"
        gather = k.nearest_v if nearest else k.deposit_v
        wp.launch(gather, dim=(W, B), device=self.dev,
                  inputs=inputs(gather, d=d, **{"r" if nearest else "f": frac}, lohi=lohi, **per, **_named(cur),
                                **_named(nxt, "2"), W=W))

    # -- statistics ---------------------------------------------------------------
    def _observe(self, n, cur, arch, rows, slot, counts, hub, rbuf, rxbuf, pbuf):
        p, W = self.plan, self.plan.width
        d = n + 1
        hd = p.hist_depths.index(d) if d in p.hist_depths else -1
        rd = p.response_depths.index(d) if (p.response and d in p.response_depths) else -1
        pd = p.pressure_depths.index(d) if d in p.pressure_depths else -1
        if not (p.profile or p.response or hd >= 0 or pd >= 0):
            return                                                     # nothing observed at this depth
        mean_d = float(p.nominal_means[n]) if hd >= 0 else 1.0
        umax = float(p.hist_umax) if p.hist_bins else 1.0
        bpu = p.hist_bins / p.hist_umax if p.hist_bins else 1.0
        wp.launch(self.k.observe, dim=(rows.shape[2],), device=self.dev,
                  inputs=inputs(self.k.observe, **_named(cur), arch=arch, W=W, n=n, tau0=float(p.tau0), slot=slot,
                                rows=rows, profile=int(p.profile), hd=hd, mean_d=mean_d, umax=umax, bpu=bpu,
                                bins=p.hist_bins, counts=counts, hub=hub, rd=rd, half=(n // 2) % W, h=0.5 * (n % 2),
                                source=p.response_source, rbuf=rbuf, rxbuf=rxbuf, pd=pd, pbuf=pbuf))

    def _flush(self, obs: RowObservers, pending: list, rows, B: int):
        """Merge the per-realisation row statistics of ``pending`` generations into granule moments.

        The site moments of all pending generations are cut into granules in one vectorised call
        (:func:`site_moments`): a per-generation, per-granule Python loop here cost more host time than
        a generation's kernels on CUDA."""
        p, W = self.plan, self.plan.width
        R = rows.numpy()[:, :len(pending)]                             # (slots, pending, B)
        if p.profile:
            prof, shear, depth = (site_moments(R[a], R[a + 1], W) for a in (0, 2, 4))
        for j, n in enumerate(pending):
            if p.profile:
                obs._add("profile", prof[j])
                obs._add("profile_shear", shear[j])
                obs._add("gen_depth", depth[j])
                obs._add("arch_fraction", granule_moments(R[6, j]))
            if p.response:
                cx = R[7, j]
                obs._add("centroid", granule_moments(cx))
                obs._add("centroid2", granule_moments(cx * cx))

    def _finish(self, obs: RowObservers, counts, hub, rbuf, rxbuf, pbuf, B: int):
        """Histogram, binned-response and pressure statistics, in the reference's order of depths."""
        p, W = self.plan, self.plan.width
        if p.hist_depths:
            C = counts.numpy()                                         # (nh, bins + 2, B)
            Hm = hub.numpy()
            for hd in (p.hist_depths.index(dd) for dd in sorted(set(p.hist_depths))):   # generation order
                obs._add("hist_counts", granule_counts(C[hd].T.astype(np.int64)))
                obs._add("hist_u", site_moments(Hm[hd, 0], Hm[hd, 1], W))
        if p.response and p.response_depths:
            Rt, Rx = rbuf.numpy(), rxbuf.numpy()                       # (nr, W, B)
            for rd in (p.response_depths.index(dd) for dd in sorted(set(p.response_depths))):
                bt = Rt[rd].T
                obs._add("response", granule_moments(bt))
                obs._add("response_shear", granule_moments(Rx[rd].T))
                for r, s in obs.samples.items():
                    s[rd] = bt[r - obs.r0]
        if p.pressure_depths:
            P = pbuf.numpy()                                           # (npd, W, B), depths increasing
            for pd in range(len(p.pressure_depths)):
                obs._add("pressure", granule_moments(P[pd].T))


def site_moments(sums: np.ndarray, m2: np.ndarray, width: int) -> list[Moments] | Moments:
    """Granule moments over (realisations × points) from each realisation's sum and centred M2 (Chan merge).

    ``sums``, ``m2``: (B,) or (rows, B), per realisation its sum S_r and centred M2_r over its ``width``
    points.  Per granule of n realisations: mean = ΣS_r/(n·W), M2 = ΣM2_r + W·Σ(S_r/W - mean)².  Returns
    one :class:`Moments` of shape (n_granules,) for a 1-D input, else a list of them, one per row.  The
    granules are reduced along a contiguous last axis, so each granule's sums are the bits of reducing
    that granule alone (pairwise summation per row).
    """
    one = sums.ndim == 1
    sums, m2 = np.atleast_2d(sums), np.atleast_2d(m2)
    ns, means, m2s = [], [], []
    for s, q in zip(split_granules(sums.T, GRANULE), split_granules(m2.T, GRANULE)):
        s = np.ascontiguousarray(np.moveaxis(s, -1, 0))                # (rows, granules, k)
        q = np.ascontiguousarray(np.moveaxis(q, -1, 0))
        n = s.shape[-1] * width
        mean = s.sum(axis=-1) / n
        dev = s / width - mean[..., None]
        ns.append(np.full(mean.shape[-1], n, np.int64))
        means.append(mean)
        m2s.append(q.sum(axis=-1) + width * (dev * dev).sum(axis=-1))
    n, mean, m2 = np.concatenate(ns), np.concatenate(means, -1), np.concatenate(m2s, -1)
    out = [Moments(n, mean[j], m2[j]) for j in range(mean.shape[0])]
    return out[0] if one else out


def _sorted_granules(obs: RowObservers) -> list[dict]:
    assert obs.nG == n_granules(obs.r1 - obs.r0)
    return obs.granules()
