"""Results files describe themselves (CF conventions as far as they apply): a ``Conventions`` root
attribute, ``long_name`` and ``units`` on every coordinate and every numeric variable, units that
pint parses (with grainstress's named units from the file's own ``units_definitions``), and
physical positions beside the indices: ``t`` (depth below the top row), ``x_source`` (x from the
response's source column) and ``x_apex`` (x from the pile's axis).  Positions are exact lattice
geometry: compared exactly (they are sums of integers and halves)."""
from __future__ import annotations

import numpy as np
import pint
import pint_xarray  # noqa: F401  (registers the .pint accessor)
import pytest
import xarray as xr

import grainstress
from grainstress.observables.layout import UNITS


def _open(path):
    return xr.open_dataset(path, engine="h5netcdf")


def _registry_from_file(ds) -> pint.UnitRegistry:
    """A pint registry built from the file alone: its units_definitions, one per line."""
    ureg = pint.UnitRegistry(force_ndarray_like=True)
    for line in ds.attrs["units_definitions"].splitlines():
        ureg.define(line)
    return ureg


@pytest.fixture(scope="module")
def q_file(tmp_path_factory):
    scene = grainstress.Scene.from_dict({
        "silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 32, "seed": 1},
        "observe": {"depths": [4, 8], "histogram": {"bins": 10, "u_max": 4.0},
                    "response": {"depths": [4, 7], "samples": 1, "source": 5}, "correlation": {"max_lag": 3},
                    "fields": True},
        "run": {"backend": "numpy"}})
    path = tmp_path_factory.mktemp("cf") / "q.h5"
    grainstress.run(scene, path)
    return path


def test_root_attributes_name_the_conventions_and_the_paper(q_file):
    ds = _open(q_file)
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert "10.1103/PhysRevE.57.4441" in ds.attrs["references"]
    assert "grain_weight = [grain_weight]" in ds.attrs["units_definitions"].splitlines()


def test_every_coordinate_and_numeric_variable_has_long_name_and_units(q_file):
    ds = _open(q_file)
    for name, v in {**ds.coords, **ds.data_vars}.items():
        if v.dtype.kind in "biuf":
            assert v.attrs.get("long_name"), name
            assert v.attrs.get("units"), name


@pytest.mark.parametrize("model, observe", [
    ({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.5}},
     {"depths": [8], "histogram": {"bins": 6, "u_max": 3.0}, "response": {"depths": [8]}, "outflow": True}),
    ({"kind": "characteristics", "c0": 1.0, "delta": 0.1},
     {"depths": [8], "histogram": {"bins": 6, "u_max": 3.0}, "response": {"depths": [8]}}),
], ids=["three_leg-open", "characteristics"])
def test_other_models_files_are_described_and_quantify(tmp_path, model, observe):
    open_sides = "outflow" in observe
    scene = grainstress.Scene.from_dict({
        "silo": {"width": 16, "height": 8, "boundary": "open" if open_sides else "periodic"}, "model": model,
        "ensemble": {"realisations": 32, "seed": 2}, "observe": observe, "run": {"backend": "numpy"}})
    grainstress.run(scene, tmp_path / "m.h5")
    ds = _open(tmp_path / "m.h5").drop_vars("scene_toml")
    for name, v in {**ds.coords, **ds.data_vars}.items():
        if v.dtype.kind in "biuf":
            assert v.attrs.get("long_name") and v.attrs.get("units"), name
    q = ds.pint.quantify(unit_registry=_registry_from_file(ds))
    assert str(q.profile_mean.pint.units) == "grain_weight"


def test_pint_xarray_quantifies_every_variable_with_the_files_own_unit_definitions(q_file):
    ds = _open(q_file).drop_vars("scene_toml")
    ureg = _registry_from_file(ds)
    q = ds.pint.quantify(unit_registry=ureg)
    assert q.profile_mean.pint.units == ureg.grain_weight
    assert q.correlation.pint.units == ureg.grain_weight ** 2
    assert q.profile_var.pint.units == ureg.grain_weight ** 2
    assert q.centroid2_mean.pint.units == ureg.column_spacing ** 2
    assert q.hist_density.pint.units == ureg.dimensionless
    assert q.x_source.pint.units == ureg.column_spacing
    assert q.t.pint.units == ureg.row_spacing
    # quantities combine and convert: the mean weight at depth d is d grain weights (periodic silo)
    w = q.profile_mean.pint.to("grain_weight").pint.magnitude
    np.testing.assert_allclose(w, ds.depth.values, rtol=1e-12)      # rounding of the float64 sums


def test_every_unit_of_the_layout_parses_with_grainstress_units():
    ureg = grainstress.observables.units.registry()
    bad = {k: u for k, u in UNITS.items() if not _parses(ureg, u)}
    assert not bad


def _parses(ureg, unit: str) -> bool:
    try:
        ureg.Unit(unit)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, ValueError, AttributeError):
        return False
    return True


def test_x_source_is_x_relative_to_the_source_with_the_half_column_stagger(q_file):
    ds = _open(q_file)
    xs = ds.x_source
    assert xs.dims == ("response_depth", "x")
    i = np.arange(16)
    # N = 2: rows t = d - 1 odd are shifted by half a column (figure liufig); source column 5
    np.testing.assert_array_equal(xs.sel(response_depth=4).values, i + 0.5 - 5)
    np.testing.assert_array_equal(xs.sel(response_depth=7).values, i + 0.0 - 5)
    assert "x_source" in ds.response_mean.coords and "t" in ds.profile_mean.coords
    np.testing.assert_array_equal(ds.t.values, ds.depth.values - 1.0)


def test_x_apex_of_a_pile_is_relative_to_its_axis(tmp_path):
    scene = grainstress.Scene.from_dict({
        "silo": {"width": 30, "height": 12}, "pile": {"slope_deg": 45},
        "model": {"q": {"family": "fixed"}, "bias": {"V0": 0.3, "noise": 0.0}},
        "ensemble": {"realisations": 1}, "observe": {"depths": [6, 12], "pressure": True, "profile": False},
        "run": {"backend": "numpy"}})
    grainstress.run(scene, tmp_path / "pile.h5")
    ds = _open(tmp_path / "pile.h5")
    xa = ds.x_apex
    assert xa.attrs["units"] == "column_spacing"
    np.testing.assert_array_equal(xa.sel(pressure_depth=6).values, np.arange(30) + 0.5 - 15)
    np.testing.assert_array_equal(xa.sel(pressure_depth=12).values, np.arange(30) + 0.5 - 15)
    # the pile's weight is symmetric about x_apex = 0: w(x) = w(-x), exactly (no disorder, V0 sign(x) bias)
    p = ds.pressure_mean.sel(pressure_depth=12)
    by_x = dict(zip(xa.sel(pressure_depth=12).values.tolist(), p.values.tolist()))
    for x, w in by_x.items():
        if -x in by_x:
            assert w == pytest.approx(by_x[-x], rel=1e-12, abs=1e-12)


def test_characteristics_depth_is_in_column_spacings_a(tmp_path):
    scene = grainstress.Scene.from_dict({
        "silo": {"width": 16, "height": 6}, "model": {"kind": "characteristics", "c0": 2.0, "delta": 0.0},
        "ensemble": {"realisations": 1}, "observe": {"depths": [6], "profile": True},
        "run": {"backend": "numpy"}})
    grainstress.run(scene, tmp_path / "c.h5")
    ds = _open(tmp_path / "c.h5")
    assert ds.t.attrs["units"] == "column_spacing"
    np.testing.assert_allclose(ds.t.values, np.arange(6) / (2 * 2.0), rtol=0, atol=1e-15)   # n a/(2 c0)
