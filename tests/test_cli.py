"""The command line: run, validate, scenes, plot; ``python -m grainstress`` works the same."""
import subprocess
import sys

import xarray as xr
from typer.testing import CliRunner

from grainstress.cli import app

runner = CliRunner()
SMALL = ["--set", "silo.width=32", "--set", "silo.height=16", "--set", "ensemble.realisations=40",
         "--set", "observe.depths=[16]", "--set", "observe.response.depths=[16]", "--set", "run.backend='numpy'"]


def test_scenes_lists_builtin_scenes_one_line_each():
    r = runner.invoke(app, ["scenes"])
    assert r.exit_code == 0
    lines = r.output.strip().splitlines()
    assert any(line.startswith("default ") for line in lines)


def test_validate_prints_resolved_scene_and_effects():
    r = runner.invoke(app, ["validate", "default"])
    assert r.exit_code == 0
    assert "[silo]" in r.output and "# effects compiled in:" in r.output and "rng=philox4x32-10" in r.output


def test_validate_reports_errors_with_key_paths(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[silo]\nwidth = 0\nheight = 3\n[ensemble]\nrealisations = 2\n")
    r = runner.invoke(app, ["validate", str(bad)])
    assert r.exit_code == 2
    assert "silo.width: must be >= 2, got 0" in r.output


def test_run_writes_h5_and_png_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "o.h5"
    r = runner.invoke(app, ["run", "-o", str(out), *SMALL])
    assert r.exit_code == 0, r.output
    assert out.exists() and out.with_suffix(".png").exists()
    assert "site-updates/s" in r.output
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert int(ds.attrs["realisations_completed"]) == 40
    r = runner.invoke(app, ["run", "-o", str(out), *SMALL])
    assert r.exit_code == 2 and "--overwrite" in r.output
    r = runner.invoke(app, ["plot", str(out), "-o", str(tmp_path / "p.png")])
    assert r.exit_code == 0 and (tmp_path / "p.png").stat().st_size > 1000


def test_run_no_figure_writes_the_results_alone_and_plot_draws_them_later(tmp_path):
    out = tmp_path / "o.h5"
    r = runner.invoke(app, ["run", "-o", str(out), "--no-figure", *SMALL])
    assert r.exit_code == 0, r.output
    assert out.exists() and not out.with_suffix(".png").exists()
    assert r.output.strip().splitlines()[-1] == f"wrote {out}"
    r = runner.invoke(app, ["plot", str(out)])
    assert r.exit_code == 0 and out.with_suffix(".png").stat().st_size > 1000


def test_python_dash_m_grainstress(tmp_path):
    r = subprocess.run([sys.executable, "-m", "grainstress", "scenes"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "default" in r.stdout
