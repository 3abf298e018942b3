"""The units of results files, written as CF and UDUNITS-2 spell them, with the lattice's own units.

Dimensionless quantities (ratios, fractions, probability densities of u = w/<w>, counts, indices)
have units ``"1"``.  Three quantities have no SI unit and get a named unit each, defined for pint
by :data:`DEFINITIONS` (stored in every results file as the root attribute ``units_definitions``):

* ``grain_weight``: the weight w_g of one grain, the unit of ``load.grain_weight`` and of the
  overloads; the forces (w, σzz = F_t, σxz = F_x) are in it;
* ``column_spacing``: the horizontal spacing of the lattice's columns (for the characteristics
  network, the paper's a); x, lags, centroids and peak positions are in it;
* ``row_spacing``: the vertical spacing of the rows (the paper's τ); the depth t of the lattice
  models is in it (for N = 2 the paper's a is half a column spacing, section 2).

>>> squared("grain_weight"), squared("1"), squared("column_spacing^2")
('grain_weight^2', '1', 'column_spacing^4')
>>> ureg = registry()
>>> str(ureg.Quantity(3.0, "grain_weight^2").units)
'grain_weight ** 2'
"""
from __future__ import annotations

import re

GRAIN_WEIGHT = "grain_weight"
COLUMN = "column_spacing"
ROW = "row_spacing"
DIMENSIONLESS = "1"

DEFINITIONS = (
    f"{GRAIN_WEIGHT} = [grain_weight]",
    f"{COLUMN} = [lattice_width]",
    f"{ROW} = [lattice_depth]",
)
"""pint definitions of the named units, one per line (``UnitRegistry.define`` reads each)."""

NOTE = ("units follow UDUNITS-2 syntax; grain_weight (the weight w_g of one grain), column_spacing "
        "(horizontal lattice spacing) and row_spacing (vertical lattice spacing, the paper's tau) are "
        "grainstress's own named units, defined for pint by units_definitions")
"""What the root attribute ``units_note`` says."""


def squared(unit: str) -> str:
    """The unit of a variance: ``u^2`` (a power already present is doubled; ``"1"`` stays ``"1"``)."""
    if unit == DIMENSIONLESS:
        return unit
    m = re.fullmatch(r"([A-Za-z_]+)\^(\d+)", unit)
    if m:
        return f"{m.group(1)}^{2 * int(m.group(2))}"
    if re.fullmatch(r"[A-Za-z_]+", unit):
        return f"{unit}^2"
    return f"({unit})^2"


def registry():
    """A pint UnitRegistry that knows grainstress's named units (needs pint, e.g. ``pip install pint-xarray``).

    Use it to quantify a results file: ``xr.open_dataset(path, engine="h5netcdf").pint.quantify(
    unit_registry=grainstress.observables.units.registry())``.
    """
    import pint

    ureg = pint.UnitRegistry(force_ndarray_like=True)     # as pint-xarray needs
    for line in DEFINITIONS:
        ureg.define(line)
    return ureg
