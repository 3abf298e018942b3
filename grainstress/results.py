"""Results of a run: merged statistics, exposed as an ``xarray.Dataset``.

>>> import grainstress
>>> scene = grainstress.Scene.from_dict({
...     "silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 40, "seed": 1},
...     "observe": {"depths": [8], "histogram": {"bins": 10, "u_max": 4.0}},
...     "run": {"backend": "numpy"}})
>>> res = grainstress.run(scene)
>>> float(res.dataset.profile_mean.sel(depth=8))   # <w> = depth x grain weight, exactly
8.0
>>> int(res.dataset.hist_counts.sum()) + int(res.dataset.hist_over.sum())  # every site counted
640
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from grainstress.models.q.plan import QPlan
from grainstress.observables.layout import COUNT_DIMS, DESCRIPTIONS, MOMENT_DIMS, UNITS, coords
from grainstress.scene import Scene


@dataclass
class Results:
    """Merged statistics of ``completed`` realisations of ``scene``.

    ``state`` maps observable keys (see :mod:`grainstress.observables.layout`)
    to :class:`Moments` or integer counts; ``samples`` maps realisation index
    to its unaveraged response (response_depth, x); ``fields`` to its full
    fields (channel, depth, x).
    """

    scene: Scene
    plan: QPlan
    state: dict[str, Any]
    completed: int
    samples: dict[int, np.ndarray] = field(default_factory=dict)
    fields: dict[int, np.ndarray] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    path: str | None = None
    tree: Any = None    # the MergeTree behind ``state`` (what --resume continues)

    @property
    def dataset(self) -> xr.Dataset:
        """Every observable as a variable with named dimensions and coordinates."""
        return to_dataset(self)

    def __repr__(self) -> str:
        return (f"Results(scene={self.scene.name!r}, completed={self.completed}/"
                f"{self.scene.ensemble.realisations}, observables={sorted(self.state)})")


def to_dataset(res: Results) -> xr.Dataset:
    """The results as an xarray Dataset (the variables of :func:`variables`)."""
    data, c, attrs = variables(res)
    ds = xr.Dataset(data, coords=c)
    ds.attrs.update(attrs)
    return ds


def variables(res: Results) -> tuple[dict, dict, dict]:
    """``(data, coords, attrs)`` of the results as plain NumPy: data name -> (dims, values, attrs),
    coordinate name -> 1-D values, file attributes.  The HDF5 writer uses these directly: building
    an xarray Dataset costs ~0.8 ms per batch, and the first one in a process imports dask.array
    (0.3-0.5 s), which the runner's per-batch file update need not pay."""
    plan = res.plan
    c = coords(plan)
    data: dict[str, tuple] = {}
    used_dims = set()
    for key, m in res.state.items():
        if key in COUNT_DIMS:
            counts = np.asarray(m)
            dims = ("hist_depth", "w_bin")
            data["hist_counts"] = (dims, counts[:, 1:-1], {"long_name": "counts of u = w/<w>_d per bin"})
            data["hist_under"] = (("hist_depth",), counts[:, 0], {"long_name": "counts with u < 0"})
            data["hist_over"] = (("hist_depth",), counts[:, -1], {"long_name": "counts with u >= u_max"})
            du = plan.hist_umax / plan.hist_bins
            total = counts.sum(axis=1, keepdims=True)
            with np.errstate(invalid="ignore", divide="ignore"):
                data["hist_density"] = (dims, counts[:, 1:-1] / (total * du),
                                        {"long_name": "probability density of u = w/<w>_d", "units": "1"})
            used_dims.update(dims)
            continue
        dims = MOMENT_DIMS[key]
        used_dims.update(dims)
        attrs = {"long_name": DESCRIPTIONS[key], "units": UNITS[key]}
        data[f"{key}_n"] = (dims, np.broadcast_to(m.n, m.mean.shape).copy(), {"long_name": "count"})
        data[f"{key}_mean"] = (dims, m.mean, attrs)
        data[f"{key}_m2"] = (dims, m.m2, {"long_name": "sum of squared deviations (Chan)"})
        data[f"{key}_var"] = (dims, m.var, {"long_name": "sample variance", "units": f"({UNITS[key]})^2"})
        data[f"{key}_sem"] = (dims, m.sem, {"long_name": "standard error of the mean", "units": UNITS[key]})
    if "corr" in res.state:
        corr = res.state["corr"].mean - res.state["corr_mean"].mean[:, None] ** 2
        data["correlation"] = (("corr_depth", "lag"), corr,
                               {"long_name": "connected correlation C(x,t) = <w(i)w(i+x)> - <w>^2",
                                "units": "grain weight^2"})
    if getattr(plan, "tensorial", False):
        for name, (dims, values, attrs) in _tensorial_derived(res.state, plan).items():
            data[name] = (dims, values, attrs)
            used_dims.update(dims)
    if hasattr(plan, "derived_variables"):  # a model's own derived variables (models/characteristics/plan.py)
        for name, (dims, values, attrs) in plan.derived_variables(res.state).items():
            data[name] = (dims, values, attrs)
            used_dims.update(dims)
    if res.samples:
        idx = sorted(res.samples)
        data["response_samples"] = (("sample", "response_depth", "x"), np.stack([res.samples[i] for i in idx]),
                                    {"long_name": "unaveraged response of single realisations"})
        used_dims.update(("sample", "response_depth", "x"))
    if res.fields:
        idx = sorted(res.fields)
        f = np.stack([res.fields[i] for i in idx])
        data["field_w"] = (("field_realisation", "depth", "x"), f[:, 0], {"units": "grain weight"})
        if f.shape[1] > 1:
            data["field_g"] = (("field_realisation", "depth", "x"), f[:, 1], {"units": "1"})
        c["field_realisation"] = np.asarray(idx)
        used_dims.update(("field_realisation", "depth", "x"))
    attrs = dict(res.provenance)
    attrs["realisations_completed"] = res.completed
    return data, {k: v for k, v in c.items() if k in used_dims}, attrs


def _tensorial_derived(state: dict, plan) -> dict[str, tuple]:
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
                             {"long_name": "c_R estimate tan(psi) <X_+ - X_->/(2t) (eq. Pa)", "units": "1"})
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
                                                    "units": "column spacing"})
        out["peak_width_sem"] = (("depth", "half"), sem, {"long_name": "standard error of peak_width",
                                                          "units": "column spacing"})
    return out
