"""Result variables the 2+1-D q-model derives from its merged statistics."""
from __future__ import annotations


def derived_variables(state: dict, plan) -> dict[str, tuple]:
    """``correlation_radial`` (corr_depth, corr_radius): the connected correlation C(r, t) =
    <c(r)> - <δw>², c(r) the per-realisation mean of δw_i·δw_{i+Δ} over the lag vectors of the
    annulus r <= |Δ| < r + 1 (``corr_radial``), <δw> the mean of the site means (``corr_mean``)."""
    out = {}
    if "corr_radial" in state:
        c = state["corr_radial"].mean - state["corr_mean"].mean[:, None] ** 2
        out["correlation_radial"] = (("corr_depth", "corr_radius"), c,
                                     {"long_name": "connected correlation C(r,t) = <w(i)w(i+D)>_{|D| in [r, r+1)} - <w>^2",
                                      "units": "grain weight^2"})
    return out
