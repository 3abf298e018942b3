"""Host-side pieces shared by the scalar (:mod:`.qmodel`) and tensorial (:mod:`.tensorial`) kernels.

The choice of kernel design per batch, the batch budgets, and the conversion
of the per-granule accumulators (already on the host as NumPy arrays) into
the :class:`~grainstress.observables.moments.Moments` of the summaries that
both model families report (profile, histogram of u, correlation) and the
rows they keep (response samples, full fields).  Nothing here launches a
kernel.
"""
from __future__ import annotations

import numpy as np

from grainstress.observables.moments import GRANULE, Moments
from grainstress.backends.taichi import runtime
from grainstress.backends.contract import MAX_FIELDS
from grainstress.backends.taichi.layout import TILE

BATCH_BUDGET_BYTES = {"cpu": 256 << 20, "cuda": 2 << 30}
SWEEP_MAX_WIDTH_CUDA = 1 << 11      # a CUDA thread per realisation only for narrow silos
MIN_SWEEP_REALISATIONS_CUDA = 16384  # ... and only with enough realisations to fill the GPU


def choose_design(device: str, width: int, nb: int) -> str:
    """The kernel design for a batch of ``nb`` realisations of ``width`` columns (both give the same bits).

    CPU: ``sweep`` (a thread per realisation, rows streamed through L1, the leg amounts
    never stored) runs ~1.9x faster per core than ``rows`` (measured on 4 x 2^20 x 64,
    float64: 180 vs 96 M site-updates/s per core), so ``rows`` is used only when a row
    spans several tiles and there are at least 3 threads per realisation (e.g. one silo
    of 10^6 columns on a many-core host).  CUDA: ``sweep`` needs many realisations of
    narrow silos to fill the GPU; otherwise ``rows`` parallelises over columns too.
    """
    if device == "cpu":
        return "rows" if width > TILE and 3 * nb <= runtime.cpu_threads() else "sweep"
    ok = width <= SWEEP_MAX_WIDTH_CUDA and nb >= MIN_SWEEP_REALISATIONS_CUDA
    return "sweep" if ok else "rows"


def granule_counts(nb: int) -> list[int]:
    """Realisations per granule of a batch of ``nb`` (GRANULE each, the last may be short)."""
    return [min(GRANULE, nb - GRANULE * g) for g in range(-(-nb // GRANULE))]


def mom(n: int, mean, m2) -> Moments:
    """Moments of n values per element (the count broadcast to the shape of the mean)."""
    mean = np.array(mean, dtype=np.float64)
    return Moments(np.full(mean.shape, n, np.int64), mean, np.array(m2, dtype=np.float64))


def pair(n: int, left, right) -> Moments:
    """Moments of shape (rows, 2) from the (mean, M2) of the two halves or sides."""
    return mom(n, np.stack([left[0], right[0]], axis=-1), np.stack([left[1], right[1]], axis=-1))


def common_summaries(plan, sp, g: int, c: int, AD, prof: int, HC, AH, AC) -> dict:
    """The summaries of granule ``g`` (``c`` realisations) that every model reports, in the reference's order.

    Host copies of the accumulators: the profile's (mean, M2) at ``AD[g, :, prof]``, ``prof + 1``
    (read with ``plan.profile``); the histogram counts ``HC[g]`` and moments of u ``AH[g, :, 0|1]``
    (with histogram depths); the correlation accumulators ``AC[g]`` (with correlation depths).
    """
    W, L = sp.W, plan.corr_max_lag
    d = {}
    if plan.profile:
        d["profile"] = mom(c * W, AD[g, :, prof], AD[g, :, prof + 1])
    if sp.hist_slots:
        d["hist_counts"] = HC[g].astype(np.int64)
        d["hist_u"] = mom(c * W, AH[g, :, 0], AH[g, :, 1])
    if sp.corr_slots:
        d["corr"] = mom(c, AC[g, :, :L + 1, 0], AC[g, :, :L + 1, 1])
        d["corr_mean"] = mom(c, AC[g, :, L + 1, 0], AC[g, :, L + 1, 1])
    return d


def rows_kept(plan, resp_slots, r0: int, r1: int, response_rows, full_fields):
    """Unaveraged response samples and full fields of the first realisations.

    ``response_rows()``: g at the response depths on the host, ``[r - r0, slot]`` a row of W
    (called only when samples are kept); ``full_fields()``: ``FW`` on the host (only with fields).
    """
    samples, fields = {}, {}
    if plan.response_samples and r0 < plan.response_samples:
        RS = response_rows()
        rd = plan.response_depths
        for r in range(r0, min(r1, plan.response_samples)):
            s = np.zeros((len(rd), plan.width))
            for j, dep in enumerate(rd):
                if rd.index(dep) == j:       # as the reference: the first listing of a depth
                    s[j] = RS[r - r0, resp_slots.index(dep)]
            samples[r] = s
    if plan.fields and r0 < MAX_FIELDS:
        FW = full_fields()
        for r in range(r0, min(r1, MAX_FIELDS)):
            fields[r] = FW[r - r0].copy()
    return samples, fields
