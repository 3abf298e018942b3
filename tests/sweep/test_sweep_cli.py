"""``grainstress sweep``: the same file as ``grainstress.sweep``, and the CLI's resume/overwrite rules."""
from typer.testing import CliRunner

import grainstress
from grainstress.cli import app
from grainstress.runners.sweep import open_sweep

from tests.sweep._helpers import assert_bits_equal, scene

runner = CliRunner()


def test_cli_sweep_writes_the_python_sweep(tmp_path):
    sc = scene()
    toml = tmp_path / "three_leg.toml"
    toml.write_text(sc.to_toml())
    out = tmp_path / "cli.h5"
    r = runner.invoke(app, ["sweep", str(toml), "--vary", "model.p.p_max=0.5:1.0:2", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "point 2/2: model.p.p_max=1.0" in r.output and "wrote" in r.output
    py = grainstress.sweep(sc, {"model.p.p_max": [0.5, 1.0]})
    assert_bits_equal(open_sweep(out), py, names=[v for v in py.variables if not v.startswith("point_")])
    r = runner.invoke(app, ["sweep", str(toml), "--vary", "model.p.p_max=0.5:1.0:2", "-o", str(out)])
    assert r.exit_code == 2 and "--overwrite" in r.output
    r = runner.invoke(app, ["sweep", str(toml), "--vary", "model.p.p_max=0.5:1.0:2", "-o", str(out), "--resume", "-q"])
    assert r.exit_code == 0 and r.output == ""
