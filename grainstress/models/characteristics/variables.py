"""Variables derived from the characteristics network's observables (section ``numerics``).

* ``hist_negative_fraction``: fraction of the points with F_t < 0 (the
  under-flow count of ``hist_counts`` over the total): "a nonzero
  probability of observing negative weights";
* ``hist_positive_density``: P(u), u = F_t/<F_t>_d, of the points with
  F_t >= 0 only ("histograms ... from which negative values have been
  removed", figure ``histo3leg``): counts per bin over (total - negatives)·du,
  so that it integrates to 1 over [0, ∞) (the over-flow bin included);
* ``arch_total``: the number of points born by the arching rule at each
  depth, over all realisations (``arch_fraction`` mean × width × count).
"""
from __future__ import annotations

import numpy as np


def derived_variables(state: dict, plan) -> dict[str, tuple]:
    out = {}
    if "hist_counts" in state:
        counts = np.asarray(state["hist_counts"])
        total = counts.sum(axis=1)
        positive = total - counts[:, 0]
        du = plan.hist_umax / plan.hist_bins
        with np.errstate(invalid="ignore", divide="ignore"):
            out["hist_negative_fraction"] = (("hist_depth",), counts[:, 0] / total,
                                             {"long_name": "fraction of points with F_t < 0", "units": "1"})
            out["hist_positive_density"] = (("hist_depth", "w_bin"), counts[:, 1:-1] / (positive[:, None] * du),
                                            {"long_name": "probability density of u = F_t/<F_t>_d among the "
                                                          "points with F_t >= 0", "units": "1"})
    if "arch_fraction" in state:
        m = state["arch_fraction"]
        n = np.broadcast_to(m.n, m.mean.shape)
        out["arch_total"] = (("depth",), np.rint(m.mean * n * plan.width).astype(np.int64),
                             {"long_name": "points born by the arching rule, all realisations", "units": "1"})
    return out
