"""``grainstress plot OUT.h5 --what ...`` and the figure ``grainstress run`` draws for its scene."""
import numpy as np
from typer.testing import CliRunner

import grainstress
import grainstress.plot as gp
from grainstress.cli import app

runner = CliRunner()

SILO = """name = "small"
[silo]
width = 32
height = 16
[ensemble]
realisations = 64
seed = 4
[run]
backend = "numpy"
"""
OBSERVE = """[observe]
depths = [8, 16]
histogram = { bins = 12, u_max = 4.0 }
response = { depths = [8, 16], samples = 0 }
"""
PILE = """[model]
q = { family = "fixed" }
bias = { V0 = 0.3, noise = 0.2 }
[pile]
slope_deg = 45.0
[observe]
depths = [16]
pressure = true
"""


def _run(tmp_path, text, name):
    scene = tmp_path / f"{name}.toml"
    scene.write_text(text)
    out = tmp_path / f"{name}.h5"
    r = runner.invoke(app, ["run", str(scene), "-o", str(out), "-q"])
    assert r.exit_code == 0, r.output
    return out


def test_what_draws_each_observable_the_file_holds(tmp_path):
    out = _run(tmp_path, SILO + OBSERVE, "q")
    pngs = {}
    for what in ("histogram", "response", "profile"):
        png = tmp_path / f"{what}.png"
        r = runner.invoke(app, ["plot", str(out), "--what", what, "-o", str(png)])
        assert r.exit_code == 0 and f"wrote {png}" in r.output, r.output
        pngs[what] = png.read_bytes()
        assert pngs[what] == gp.save(grainstress.open(out), tmp_path / "ref.png", what).read_bytes()
    assert len(set(pngs.values())) == 3                          # three different figures


def test_what_refuses_an_observable_the_file_lacks(tmp_path):
    out = _run(tmp_path, SILO + OBSERVE, "q")
    r = runner.invoke(app, ["plot", str(out), "--what", "pressure"])
    assert r.exit_code == 2
    assert r.output.strip().splitlines() == [
        f"{out}: the results hold no pressure (set observe.pressure in the scene); they hold: histogram, response, "
        "profile"]
    r = runner.invoke(app, ["plot", str(out), "--what", "pdf"])
    assert r.exit_code == 2 and "--what: must be one of histogram, response, profile, pressure, correlation" in r.output


def test_run_draws_the_pressure_profile_of_a_pile(tmp_path):
    out = _run(tmp_path, SILO + PILE, "pile")
    drawn = out.with_suffix(".png").read_bytes()
    res = grainstress.open(out)
    assert gp.default_what(res) == "pressure"
    assert drawn == gp.save(res, tmp_path / "p.png", "pressure").read_bytes()
    assert drawn != gp.save(res, tmp_path / "q.png", "profile").read_bytes()
    assert np.isfinite(res.dataset.pressure_sem.values).all()
