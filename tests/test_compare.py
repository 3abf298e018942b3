"""``grainstress compare``: exact theory matches within error bars; the CLI prints residuals."""
import numpy as np
from typer.testing import CliRunner

import grainstress
from grainstress.cli import app
from grainstress.compare import comparisons


def test_compare_exact_results_have_order_one_residuals(scene_factory, tmp_path):
    s = scene_factory(silo={"width": 64, "height": 48}, ensemble={"realisations": 1500, "seed": 8},
                      observe={"depths": [48], "histogram": {"bins": 20, "u_max": 5.0},
                               "response": {"depths": [12, 48], "samples": 0}})
    res = grainstress.run(s, tmp_path / "c.h5")
    comps = {c.name: c for c in comparisons(res)}
    assert set(comps) >= {"profile <w>(d)", "response G(x, d=12)", "response G(x, d=48)",
                          "centroid <[x]^2>(d)", "P(u) at d=48"}
    for name, c in comps.items():
        if c.exact:
            p = c.pulls[np.isfinite(c.pulls)]
            assert np.abs(p).max() < 4.5, name           # 5σ-ish over tens of points, p < 1e-3
    r = CliRunner().invoke(app, ["compare", str(tmp_path / "c.h5")])
    assert r.exit_code == 0, r.output
    assert "max|pull|" in r.output and (tmp_path / "c.compare.png").stat().st_size > 10000
