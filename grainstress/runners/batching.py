"""How many realisations go into one batch."""
from __future__ import annotations

from grainstress.backends.contract import NUMPY_BUDGET_BYTES
from grainstress.observables.moments import GRANULE
from grainstress.scene.limits import summary_parts



def auto_batch(plan, kernel, realisations: int) -> int:
    """Realisations per batch from the memory budget and the scene, in whole granules."""
    itemsize = plan.precision.itemsize
    channels = 2 if plan.response else 1
    sites = plan.row_sites                                   # grains per row: W, or W² for 2+1-D layers
    per_real = sites * itemsize * channels * (plan.legs + 6)
    per_real += sites * 8 * (2 if plan.corr_depths else 1)  # float64 observer copies
    # per-realisation observer buffers: the response rows (float64, a row per response depth), the
    # pressure rows, and those the model adds (the tensorial sigma_xz bin counts)
    per_real += sites * 8 * (len(plan.response_depths) + len(getattr(plan, "pressure_depths", ())))
    per_real += plan.observer_bytes_per_realisation
    # the batch's per-granule summaries (a full-height profile is 3 x height float64 per granule):
    # a tall, narrow silo is bounded by these, not by its rows
    per_real += 8 * sum(summary_parts(
        sites, plan.height, len(plan.hist_depths), plan.hist_bins if plan.hist_depths else None,
        len(plan.response_depths) if plan.response else None,
        plan.corr_max_lag if getattr(plan, "corr_depths", ()) else None, plan.profile,
        bool(getattr(plan, "pressure_depths", ())), bool(getattr(plan, "outflow", False))).values()) // GRANULE
    budget = getattr(kernel, "batch_budget_bytes", NUMPY_BUDGET_BYTES)  # kernel None: on Dask workers
    n = max(1, budget // per_real)
    n = min(n, -(-realisations // GRANULE) * GRANULE)
    return max(GRANULE, (n // GRANULE) * GRANULE)
