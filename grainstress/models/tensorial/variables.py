"""Result variables the tensorial models derive from their merged statistics: the negative
fraction, P(σxz/<σzz>), the cone speed c_R(t) of the response peaks (eq. ``Pa``) and their widths."""
from __future__ import annotations

import numpy as np

from grainstress.paper.equations import cite


def derived_variables(state: dict, plan) -> dict[str, tuple]:
    """Variables derived from the tensorial observables (``grainstress.models.tensorial.numpy_observe``).

    * ``hist_negative_fraction``: fraction of sites with σzz < 0 (under-flow count / total);
    * ``hist_sxz_density``(``_sem``): P(v), v = σxz/<σzz>_d, from the per-realisation bin fractions;
    * ``cone_speed``(``_sem``): c_R(t) = tan ψ·<X_+ - X_->/(2t), t = depth - 1 rows below the source
      (physical units, x and t in the same length unit; NaN at depth 1);
    * ``peak_width``(``_sem``): width of each averaged peak, √(<V_h> + var(X_h)) (the realisations'
      own widths plus the scatter of their centroids), in column spacings; its error bar is
      √(w² + δs) - w with δs = √(sem(V)² + (var(X)·√(2/(n-1)))²), the delta-method δs/(2w) while
      δs << w², and √δs, not 0/0, where the width is zero to rounding (a disorder-free peak).
    """
    out = {}
    if "hist_counts" in state:
        counts = np.asarray(state["hist_counts"])
        with np.errstate(invalid="ignore", divide="ignore"):
            out["hist_negative_fraction"] = (("hist_depth",), counts[:, 0] / counts.sum(axis=1),
                                             {"long_name": "fraction of sites with sigma_zz < 0", "units": "1"})
    if "hist_sxz" in state:
        m = state["hist_sxz"]
        dv = 2.0 * plan.hist_umax / plan.hist_bins
        out["hist_sxz_density"] = (("hist_depth", "sxz_bin"), m.mean[:, 1:-1] / dv,
                                   {"long_name": "probability density of v = sigma_xz/<sigma_zz>_d", "units": "1"})
        out["hist_sxz_density_sem"] = (("hist_depth", "sxz_bin"), m.sem[:, 1:-1] / dv,
                                       {"long_name": "standard error of hist_sxz_density", "units": "1"})
    if "peak_sep" in state:
        sep = state["peak_sep"]
        t = np.arange(plan.height, dtype=np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            k = np.where(t > 0, plan.tan_psi / (2.0 * t), np.nan)
        out["cone_speed"] = (("depth",), sep.mean * k,
                             {"long_name": f"c_R estimate tan(psi) <X_+ - X_->/(2t) ({cite('Pa')})", "units": "1"})
        out["cone_speed_sem"] = (("depth",), sep.sem * k, {"long_name": "standard error of cone_speed", "units": "1"})
    if "peak_var" in state and "peak_x" in state:
        V, X = state["peak_var"], state["peak_x"]
        with np.errstate(invalid="ignore", divide="ignore"):
            var_x = np.nan_to_num(X.var)
            w = np.sqrt(V.mean + var_x)
            n = np.broadcast_to(X.n, X.mean.shape).astype(np.float64)
            ds = np.sqrt(V.sem ** 2 + (var_x * np.sqrt(2.0 / np.maximum(n - 1.0, 1.0))) ** 2)
            # sqrt(s + ds) - sqrt(s), written without cancellation: ds/(2w) while ds << w², and still
            # finite for a width that is zero to rounding (no disorder), where ds/(2w) would be 0/0
            sem = np.where(ds > 0, ds / (np.sqrt(w * w + ds) + w), 0.0)
        out["peak_width"] = (("depth", "half"), w, {"long_name": "width of each averaged response peak",
                                                    "units": "column_spacing"})
        out["peak_width_sem"] = (("depth", "half"), sem, {"long_name": "standard error of peak_width",
                                                          "units": "column_spacing"})
    return out
