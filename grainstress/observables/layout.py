"""The output layout: which dimensions each observable's state has.

This table is the contract between kernels (which produce per-granule
summaries under these keys), the runner (which merges them), the HDF5 file
and the xarray view.  ``LAYOUT_VERSION`` changes whenever it changes; a file
of another layout version is refused on resume.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae import lattice
from grainstress.observables.units import COLUMN, DIMENSIONLESS, GRAIN_WEIGHT
from grainstress.paper.equations import cite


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

# units in UDUNITS-2 syntax, with the named lattice units of grainstress.observables.units ("1": a ratio,
# a fraction or a response per unit force)
UNITS = {
    "profile": GRAIN_WEIGHT,
    "hist_u": DIMENSIONLESS,
    "response": DIMENSIONLESS,
    "centroid": COLUMN,
    "centroid2": f"{COLUMN}^2",
    "corr": f"{GRAIN_WEIGHT}^2",
    "corr_mean": GRAIN_WEIGHT,
    "outflow": GRAIN_WEIGHT,
    "pressure": GRAIN_WEIGHT,
}

DESCRIPTIONS = {
    "profile": "w over sites and realisations at each depth",
    "hist_u": "u = w/<w>_d over sites and realisations at each histogram depth",
    "response": f"point-source response G(x,t) to a unit force over realisations ({cite('Q1')})",
    "centroid": "centroid [x](t) of the response in one realisation",
    "centroid2": "[x](t)^2 (its mean is <[x]^2>)",
    "corr": "a(x) = mean_i dw_i dw_{i+x}, dw = w - <w>_d, per realisation",
    "corr_mean": "mean_i dw_i per realisation",
    "outflow": "weight leaving through the open sides from the row of each depth (side 0 left, 1 right)",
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
    "profile_shear": GRAIN_WEIGHT,
    "hist_sxz": DIMENSIONLESS,
    "hist_sxz_u": DIMENSIONLESS,
    "response_shear": DIMENSIONLESS,
    "peak_mass": DIMENSIONLESS,
    "peak_x": COLUMN,
    "peak_var": f"{COLUMN}^2",
    "peak_sep": COLUMN,
    "outflow_shear": GRAIN_WEIGHT,
})
DESCRIPTIONS.update({
    "profile_shear": "F_x = sigma_xz over sites and realisations at each depth",
    "hist_sxz": "fraction of a realisation's sites per bin of v = sigma_xz/<sigma_zz>_d on [-u_max, u_max) "
                "(first: under, last: over)",
    "hist_sxz_u": "v = sigma_xz/<sigma_zz>_d over sites and realisations at each histogram depth",
    "response_shear": "shear response R_s(x,t): g_x to a unit vertical point force (" + cite("R'") + ")",
    "peak_mass": "response mass m_h of each half (x<0, x>0; x=0 counts 1/2 in each) per realisation",
    "peak_x": "centroid X_h of the response in each half per realisation (peak position)",
    "peak_var": "variance V_h of the response about X_h in each half per realisation (peak width^2)",
    "peak_sep": "X_+ - X_- per realisation (2 c_R t in columns)",
    "outflow_shear": "F_x leaving through the open sides from the row of each depth (side 0 left, 1 right)",
})

# -- the characteristics network (grainstress/models/characteristics/plan.py): depth = generation + 1 ----
MOMENT_DIMS.update({"gen_depth": ("depth",), "arch_fraction": ("depth",)})
UNITS.update({"gen_depth": COLUMN, "arch_fraction": DIMENSIONLESS})     # the network's a is its column spacing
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
    "centroid_xy": COLUMN,                 # the in-layer spacing, along x and y
    "centroid_r2": f"{COLUMN}^2",
    "response_xy": DIMENSIONLESS,          # per unit point force
    "response_radial": DIMENSIONLESS,      # per unit point force and grain
    "corr_radial": f"{GRAIN_WEIGHT}^2",
})
DESCRIPTIONS.update({
    "centroid_xy": "centroid ([x], [y])(t) of the response in one realisation, about the source",
    "centroid_r2": "[x]^2 + [y]^2 of the response's centroid (its mean is the centroid wandering <[r]^2>)",
    "response_xy": f"point-source response G(x, y, t) over realisations ({cite('Q1')}), [y][x]",
    "response_radial": "mean of the response over the grains of each unit annulus r <= |(x, y)| < r + 1 per "
                       "realisation",
    "corr_radial": "c(r) = mean of a(D) = mean_i dw_i dw_{i+D} over the lag vectors D with r <= |D| < r + 1, "
                   "per realisation",
})

# -- the 2+1-D tensorial model (grainstress/models/tensorial3d/plan.py): w is sigma_zz = F_t in the keys above ----
MOMENT_DIMS.update({
    "profile_shear_xy": ("depth", "axis"),
    "response_r2": ("depth",),
    "response_shear_radial": ("response_depth", "radius"),
})
UNITS.update({
    "profile_shear_xy": GRAIN_WEIGHT,
    "response_r2": f"{COLUMN}^2",             # per unit point force
    "response_shear_radial": DIMENSIONLESS,   # per unit point force and grain
})
DESCRIPTIONS.update({
    "profile_shear_xy": "F_x, F_y = sigma_xz, sigma_yz over sites and realisations at each depth",
    "response_r2": "S(t) = sum over the layer of |r|^2 g_t per realisation (the ring's second moment)",
    "response_shear_radial": "mean over each unit annulus of the radial horizontal response (g_x x + g_y y)/|r| "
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
    return _axis_x(plan, depth, plan.response_source)


def _axis_x(plan, depth: int, origin: float) -> np.ndarray:
    """x of every column of the row at ``depth`` from ``origin``, in column spacings: i + s_t - origin, with the
    half-column stagger s_t of even N (:func:`grainstress.formulae.lattice.row_shift`)."""
    return np.arange(plan.width) + lattice.row_shift(plan.legs, depth - 1) - origin


# long_name and units of every dimension coordinate (a model's own dims, from plan.extra_coords(), get
# their name as long_name); indices and depths d are counts, units "1"
COORD_ATTRS = {
    "depth": ("depth d: row 1 (top) ... silo.height; t = d - 1 rows below the top row", DIMENSIONLESS),
    "x": ("column index i (0 ... silo.width - 1); positions: x_source, x_apex", DIMENSIONLESS),
    "hist_depth": ("depth d of the histograms (observe.depths)", DIMENSIONLESS),
    "w_bin": ("bin centre of u = w/<w>_d", DIMENSIONLESS),
    "response_depth": ("depth d of the response (observe.response.depths)", DIMENSIONLESS),
    "corr_depth": ("depth d of the correlations (observe.depths)", DIMENSIONLESS),
    "lag": ("horizontal lag between two columns", COLUMN),
    "outflow_depth": ("depth d of the row the outflow leaves from", DIMENSIONLESS),
    "side": ("open side: 0 left, 1 right", DIMENSIONLESS),
    "sample": ("realisation index of an unaveraged response", DIMENSIONLESS),
    "field_realisation": ("realisation index of a stored field", DIMENSIONLESS),
    "pressure_depth": ("depth d of the pressure profiles (observe.depths)", DIMENSIONLESS),
    "half": ("half of the response: -1 for x < 0, +1 for x > 0", DIMENSIONLESS),
    "sxz_bin": ("bin centre of v = sigma_xz/<sigma_zz>_d", DIMENSIONLESS),
    "sxz_bin_ext": ("bin centre of v = sigma_xz/<sigma_zz>_d, with the under- and over-flow bins at -inf, +inf",
                    DIMENSIONLESS),
    # 2+1-D models (grainstress/models/q3d/plan.py extra_coords)
    "y": ("line index j of a layer (0 ... silo.width - 1)", DIMENSIONLESS),
    "axis": ("horizontal axis of a 2+1-D layer: 0 x, 1 y", DIMENSIONLESS),
    "radius": ("inner radius r of the unit annulus r <= |(x, y)| < r + 1 about the source", COLUMN),
    "corr_radius": ("inner radius r of the unit annulus r <= |lag| < r + 1 of the lag vectors", COLUMN),
}


def coord_attrs(name: str, values: np.ndarray) -> dict:
    """CF attributes of the dimension coordinate ``name``: long_name, and units unless it holds strings."""
    long_name, units = COORD_ATTRS.get(name, (name, DIMENSIONLESS))
    return {"long_name": long_name} if np.asarray(values).dtype.kind in "USO" else \
        {"long_name": long_name, "units": units}


def physical_coords(plan) -> dict[str, tuple[tuple[str, ...], np.ndarray, dict]]:
    """Positions beside the indices (CF auxiliary coordinates), name -> (dims, values, attrs):

    * ``t`` (depth): the depth of each row below the top row, (d - 1) x the plan's ``row_depth``
      (one row_spacing on the lattices; a/(2 c0) in column spacings for the characteristics network);
    * ``x_source`` (response_depth, x): x of each column relative to the response's source column, in
      column spacings (:func:`response_x`; 2D lattices);
    * ``x_apex`` (pressure_depth, x): x relative to the pile's axis (the apex), in column spacings.
    """
    step, unit = plan.row_depth
    out = {"t": (("depth",), np.arange(plan.height) * step,
                 {"long_name": "depth below the top row, t = (d - 1) x one row's depth", "units": unit})}
    if plan.response_depths and tuple(plan.sample_dims) == ("sample", "response_depth", "x"):
        out["x_source"] = (("response_depth", "x"), np.stack([response_x(plan, d) for d in plan.response_depths]),
                           {"long_name": "x relative to the source column (the point force)", "units": COLUMN})
    pressure = getattr(plan, "pressure_depths", ())
    if pressure and hasattr(plan, "pile_center"):
        out["x_apex"] = (("pressure_depth", "x"), np.stack([_axis_x(plan, d, plan.pile_center) for d in pressure]),
                         {"long_name": "x relative to the pile's axis (below the apex)", "units": COLUMN})
    return out
