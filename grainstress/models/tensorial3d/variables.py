"""Result variables the 2+1-D tensorial model derives from its merged statistics: C(r, t), the
fraction of negative σzz, and the ring radius of the response with its cone speed."""
from __future__ import annotations

import numpy as np


def derived_variables(state: dict, plan) -> dict[str, tuple]:
    """Variables derived from the observables of :mod:`grainstress.models.tensorial3d.numpy_observe`.

    * ``correlation_radial`` (corr_depth, corr_radius): C(r, t) = <c(r)> - <δσzz>², c(r) the
      per-realisation mean of δσzz_i·δσzz_{i+Δ} over the lag vectors of the annulus r <= |Δ| < r + 1;
    * ``hist_negative_fraction`` (hist_depth): the fraction of sites with σzz < 0;
    * ``ring_radius``(``_sem``) (depth): √(<S>/2), S = Σ|r|²g_t (``response_r2``), in in-layer spacings:
      exactly c0·t/tan ψ for the three-leg model at every depth (t = depth - 1; its <S> = (1 - p̄)t²),
      √((rc0)²t² + (d_t/2 - (rc0)²)t) for the random symmetric one (the lattice's bare diffusion);
    * ``cone_speed``(``_sem``) (depth): tan ψ·ring_radius/t, the c0 (or c_R) estimate in physical units
      (NaN at depth 1).
    """
    out = {}
    if "corr_radial" in state:
        c = state["corr_radial"].mean - state["corr_mean"].mean[:, None] ** 2
        out["correlation_radial"] = (("corr_depth", "corr_radius"), c,
                                     {"long_name": "connected correlation C(r,t) of sigma_zz over the lag vectors "
                                                   "with r <= |D| < r + 1", "units": "grain weight^2"})
    if "hist_counts" in state:
        counts = np.asarray(state["hist_counts"])
        with np.errstate(invalid="ignore", divide="ignore"):
            out["hist_negative_fraction"] = (("hist_depth",), counts[:, 0] / counts.sum(axis=1),
                                             {"long_name": "fraction of sites with sigma_zz < 0", "units": "1"})
    if "response_r2" in state:
        S = state["response_r2"]
        with np.errstate(invalid="ignore", divide="ignore"):
            rad = np.sqrt(np.maximum(S.mean, 0.0) / 2.0)
            sem = np.where(rad > 0, S.sem / (4.0 * rad), 0.0)             # d√(S/2) = dS/(4√(S/2))
            t = np.arange(plan.height, dtype=np.float64)
            k = np.where(t > 0, plan.tan_psi / t, np.nan)
        out["ring_radius"] = (("depth",), rad, {"long_name": "ring radius sqrt(<sum r^2 g_t>/2) of the response",
                                                "units": "in-layer spacing"})
        out["ring_radius_sem"] = (("depth",), sem, {"long_name": "standard error of ring_radius",
                                                    "units": "in-layer spacing"})
        out["cone_speed"] = (("depth",), rad * k, {"long_name": "cone speed tan(psi)*ring_radius/t", "units": "1"})
        out["cone_speed_sem"] = (("depth",), sem * k, {"long_name": "standard error of cone_speed", "units": "1"})
    return out
