"""The output layout: which dimensions each observable's state has.

This table is the contract between kernels (which produce per-granule
summaries under these keys), the runner (which merges them), the HDF5 file
and the xarray view.  ``LAYOUT_VERSION`` changes whenever it changes; a file
of another layout version is refused on resume.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import lattice


LAYOUT_VERSION = 3   # 2: the merge tree (resume state) is stored in /merge_tree, a group per node;
                     # 3: stacked, merge_tree/levels and merge_tree/KEY/{n,mean,m2|counts} with a row axis
READ_LAYOUTS = (2, 3)   # layouts this version reads (and resumes): both tree formats

# key -> dims of one granule's summary (the per-granule leading axis dropped)
MOMENT_DIMS = {
    "profile": ("depth",),
    "hist_u": ("hist_depth",),
    "response": ("response_depth", "x"),
    "centroid": ("depth",),
    "centroid2": ("depth",),
    "corr": ("corr_depth", "lag"),
    "corr_mean": ("corr_depth",),
    "outflow": ("outflow_depth", "side"),
    "pressure": ("pressure_depth", "x"),
}
COUNT_DIMS = {"hist_counts": ("hist_depth", "hist_bin_ext")}

UNITS = {
    "profile": "grain weight",
    "hist_u": "1 (w/<w>)",
    "response": "1 (per unit point force)",
    "centroid": "column spacing",
    "centroid2": "column spacing^2",
    "corr": "grain weight^2",
    "corr_mean": "grain weight",
    "outflow": "grain weight per row",
    "pressure": "grain weight",
}

DESCRIPTIONS = {
    "profile": "w over sites and realisations at each depth",
    "hist_u": "u = w/<w>_d over sites and realisations at each histogram depth",
    "response": "point-source response G(x,t) over realisations (eq. Q1)",
    "centroid": "centroid [x](t) of the response in one realisation",
    "centroid2": "[x](t)^2 (its mean is <[x]^2>)",
    "corr": "a(x) = mean_i dw_i dw_{i+x}, dw = w - <w>_d, per realisation",
    "corr_mean": "mean_i dw_i per realisation",
    "outflow": "weight leaving through the open sides below each depth (side 0 left, 1 right)",
    "pressure": "w(x) over realisations at the pressure depths (pressure profile, e.g. under a pile)",
}

# -- added by the runner to every model with a histogram (grainstress/observables/histogram.py) ----
MOMENT_DIMS["hist_frac"] = ("hist_depth", "w_bin")
UNITS["hist_frac"] = "1"
DESCRIPTIONS["hist_frac"] = ("fraction of a granule's sites (32 realisations) in each bin of u = w/<w>_d, "
                             "one sample per granule: the between-realisation error of P(u)")

# -- the tensorial models (grainstress/models/tensorial/plan.py): w is σzz = F_t in the keys above ----
MOMENT_DIMS.update({
    "profile_shear": ("depth",),
    "hist_sxz": ("hist_depth", "sxz_bin_ext"),
    "hist_sxz_u": ("hist_depth",),
    "response_shear": ("response_depth", "x"),
    "peak_mass": ("depth", "half"),
    "peak_x": ("depth", "half"),
    "peak_var": ("depth", "half"),
    "peak_sep": ("depth",),
    "outflow_shear": ("outflow_depth", "side"),
})
UNITS.update({
    "profile_shear": "grain weight",
    "hist_sxz": "1 (fraction of sites)",
    "hist_sxz_u": "1 (sigma_xz/<sigma_zz>)",
    "response_shear": "1 (per unit point force)",
    "peak_mass": "1 (per unit point force)",
    "peak_x": "column spacing",
    "peak_var": "column spacing^2",
    "peak_sep": "column spacing",
    "outflow_shear": "grain weight per row",
})
DESCRIPTIONS.update({
    "profile_shear": "F_x = sigma_xz over sites and realisations at each depth",
    "hist_sxz": "fraction of a realisation's sites per bin of v = sigma_xz/<sigma_zz>_d on [-u_max, u_max) "
                "(first: under, last: over)",
    "hist_sxz_u": "v = sigma_xz/<sigma_zz>_d over sites and realisations at each histogram depth",
    "response_shear": "shear response R_s(x,t): g_x to a unit vertical point force (eq. R')",
    "peak_mass": "response mass m_h of each half (x<0, x>0; x=0 counts 1/2 in each) per realisation",
    "peak_x": "centroid X_h of the response in each half per realisation (peak position)",
    "peak_var": "variance V_h of the response about X_h in each half per realisation (peak width^2)",
    "peak_sep": "X_+ - X_- per realisation (2 c_R t in columns)",
    "outflow_shear": "F_x leaving through the open sides below each depth (side 0 left, 1 right)",
})

# -- the characteristics network (grainstress/models/characteristics/plan.py): depth = generation + 1 ----
MOMENT_DIMS.update({"gen_depth": ("depth",), "arch_fraction": ("depth",)})
UNITS.update({"gen_depth": "lattice spacing a", "arch_fraction": "1 (fraction of points)"})
DESCRIPTIONS.update({
    "gen_depth": "depth t of the points of each generation over points and realisations (nominal: n a/(2 c0))",
    "arch_fraction": "fraction of a generation's points born by the arching rule (cones that do not meet), "
                     "per realisation",
})


# -- 2+1-D models (rows are W x W layers: grainstress/models/q3d/plan.py); profile, hist_u, hist_counts and
# corr_mean keep their 2D meaning over the W² grains of a layer (observables: backends/numpy/observe_layers.py)
MOMENT_DIMS.update({
    "centroid_xy": ("depth", "axis"),
    "centroid_r2": ("depth",),
    "response_xy": ("response_depth", "y", "x"),
    "response_radial": ("response_depth", "radius"),
    "corr_radial": ("corr_depth", "corr_radius"),
})
UNITS.update({
    "centroid_xy": "in-layer spacing",
    "centroid_r2": "in-layer spacing^2",
    "response_xy": "1 (per unit point force)",
    "response_radial": "1 (per unit point force and grain)",
    "corr_radial": "grain weight^2",
})
DESCRIPTIONS.update({
    "centroid_xy": "centroid ([x], [y])(t) of the response in one realisation, about the source",
    "centroid_r2": "[x]^2 + [y]^2 of the response's centroid (its mean is the centroid wandering <[r]^2>)",
    "response_xy": "point-source response G(x, y, t) over realisations (eq. Q1), [y][x]",
    "response_radial": "mean of the response over the grains of each unit annulus r <= |(x, y)| < r + 1 per "
                       "realisation",
    "corr_radial": "c(r) = mean of a(D) = mean_i dw_i dw_{i+D} over the lag vectors D with r <= |D| < r + 1, "
                   "per realisation",
})


def coords(plan) -> dict[str, np.ndarray]:
    """Coordinate values of every dimension used under ``plan``."""
    du = plan.hist_umax / plan.hist_bins if plan.hist_bins else 0.0
    return {
        "depth": np.arange(1, plan.height + 1),
        "x": np.arange(plan.width),
        "hist_depth": np.asarray(plan.hist_depths, dtype=np.int64),
        "w_bin": (np.arange(plan.hist_bins) + 0.5) * du,
        "response_depth": np.asarray(plan.response_depths, dtype=np.int64),
        "corr_depth": np.asarray(plan.corr_depths, dtype=np.int64),
        "lag": np.arange(plan.corr_max_lag + 1),
        "outflow_depth": np.arange(1, plan.height),
        "side": np.array([0, 1]),
        "sample": np.arange(plan.response_samples),
        "pressure_depth": np.asarray(getattr(plan, "pressure_depths", ()), dtype=np.int64),
        # tensorial models
        "half": np.array([-1, 1]),
        "sxz_bin": -plan.hist_umax + (np.arange(plan.hist_bins) + 0.5) * 2.0 * du,
        "sxz_bin_ext": np.concatenate([[-np.inf], -plan.hist_umax + (np.arange(plan.hist_bins) + 0.5) * 2.0 * du,
                                       [np.inf]]),
        **plan.extra_coords(),   # the model's own dims (2+1-D: y, axis, radius, corr_radius)
    }


def response_x(plan, depth: int) -> np.ndarray:
    """Physical x of every column at ``depth`` relative to the source (no wrapping)."""
    return np.arange(plan.width) + lattice.row_shift(plan.legs, depth - 1) - plan.response_source
