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

from grainstress.models import registry
from grainstress.observables.histogram import HIST_FRAC, density_sem
from grainstress.observables.layout import (COUNT_DIMS, DESCRIPTIONS, MOMENT_DIMS, UNITS, coord_attrs, coords,
                                            physical_coords)
from grainstress.observables.units import DEFINITIONS, GRAIN_WEIGHT, NOTE, squared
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
    plan: Any           # the model's kernel plan (models/<model>/plan.py)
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
    coordinate name -> (dims, values, attrs) (the dimension coordinates first, then the positions of
    :func:`grainstress.observables.layout.physical_coords`), file attributes (CF: :func:`cf_attributes`).  The HDF5 writer uses these directly: building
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
            data["hist_counts"] = (dims, counts[:, 1:-1], {"long_name": "counts of u = w/<w>_d per bin", "units": "1"})
            data["hist_under"] = (("hist_depth",), counts[:, 0], {"long_name": "counts with u < 0", "units": "1"})
            data["hist_over"] = (("hist_depth",), counts[:, -1], {"long_name": "counts with u >= u_max", "units": "1"})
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
        data[f"{key}_n"] = (dims, np.broadcast_to(m.n, m.mean.shape).copy(), {"long_name": "count", "units": "1"})
        data[f"{key}_mean"] = (dims, m.mean, attrs)
        data[f"{key}_m2"] = (dims, m.m2, {"long_name": "sum of squared deviations (Chan)",
                                          "units": squared(UNITS[key])})
        data[f"{key}_var"] = (dims, m.var, {"long_name": "sample variance", "units": squared(UNITS[key])})
        data[f"{key}_sem"] = (dims, m.sem, {"long_name": "standard error of the mean", "units": UNITS[key]})
    if HIST_FRAC in res.state:      # P(u)'s error bar from the spread between granules of realisations
        data["hist_density_sem"] = (("hist_depth", "w_bin"),
                                    density_sem(res.state[HIST_FRAC], plan.hist_umax / plan.hist_bins),
                                    {"long_name": "standard error of hist_density between granules of "
                                                  "32 realisations (batch means)", "units": "1"})
    if "corr" in res.state:
        corr = res.state["corr"].mean - res.state["corr_mean"].mean[:, None] ** 2
        data["correlation"] = (("corr_depth", "lag"), corr,
                               {"long_name": "connected correlation C(x,t) = <w(i)w(i+x)> - <w>^2",
                                "units": squared(GRAIN_WEIGHT)})
    # the model's own derived variables (its registry entry's ``variables``)
    for name, (dims, values, attrs) in registry.derived_variables(res.scene.model.kind, res.state, plan).items():
        data[name] = (dims, values, attrs)
        used_dims.update(dims)
    if res.samples:
        idx = sorted(res.samples)
        data["response_samples"] = (plan.sample_dims, np.stack([res.samples[i] for i in idx]),
                                    {"long_name": "unaveraged response of single realisations", "units": "1"})
        used_dims.update(plan.sample_dims)
    if res.fields:
        idx = sorted(res.fields)
        f = np.stack([res.fields[i] for i in idx])
        data["field_w"] = (("field_realisation", "depth", "x"), f[:, 0],
                           {"long_name": "w (sigma_zz) at every site of one realisation", "units": GRAIN_WEIGHT})
        if f.shape[1] > 1:
            data["field_g"] = (("field_realisation", "depth", "x"), f[:, 1],
                               {"long_name": "response g at every site of one realisation", "units": "1"})
        c["field_realisation"] = np.asarray(idx)
        used_dims.update(("field_realisation", "depth", "x"))
    attrs = {**cf_attributes(res.scene), **res.provenance, "realisations_completed": res.completed}
    out = {k: ((k,), v, coord_attrs(k, v)) for k, v in c.items() if k in used_dims}
    out.update({k: v for k, v in physical_coords(plan).items() if set(v[0]) <= used_dims})
    return data, out, attrs


def cf_attributes(scene: Scene) -> dict[str, str]:
    """The CF root attributes of a results file: ``Conventions``, ``title``, ``source``, ``references``,
    ``comment`` (the scene's description) and the named units (``units_definitions``: pint definitions,
    one per line; ``units_note``)."""
    from grainstress.version import __version__

    return {"Conventions": "CF-1.10", "title": f"grainstress results: scene {scene.name}",
            "source": f"grainstress {__version__} simulation",
            "references": "Claudin, Bouchaud, Cates & Wittmer, Models of stress fluctuations in granular media, "
                          "Phys. Rev. E 57, 4441 (1998), doi:10.1103/PhysRevE.57.4441",
            "comment": scene.description or "", "units_definitions": "\n".join(DEFINITIONS), "units_note": NOTE}
