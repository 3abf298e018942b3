"""``grainstress compare OUT.h5 [--check]``: a verdict line per comparison and the figure; ``--check``
exits 1 when a comparison fails (here: a results file rewritten with every realisation's response
scaled by 1.15, ~10 standard errors at the peak) and 0 when all pass (tolerances: grainstress/comparison.py)."""
import dataclasses

from typer.testing import CliRunner

import grainstress
from grainstress.cli import app
from grainstress.io import hdf5
from grainstress.observables.moments import MergeTree, Moments


def _scaled_response(res, f: float):
    """``res`` as if every realisation's response were f times larger: the merge tree's nodes scaled
    (mean by f, M2 by f²) and the state merged from them, so that the file is consistent in itself."""
    nodes = [(level, {**node, "response": Moments(node["response"].n, node["response"].mean * f,
                                                  node["response"].m2 * f * f)}) for level, node in res.tree.nodes]
    tree = MergeTree(nodes, res.tree.count)
    return dataclasses.replace(res, tree=tree, state=tree.result())


def test_compare_check_passes_a_good_file_and_fails_a_tampered_one(scene_factory, tmp_path):
    s = scene_factory(silo={"width": 64, "height": 48}, ensemble={"realisations": 640, "seed": 8},
                      observe={"depths": [48], "histogram": {"bins": 20, "u_max": 5.0},
                               "response": {"depths": [12, 48], "samples": 0}})
    good = tmp_path / "c.h5"
    grainstress.run(s, good)
    r = CliRunner().invoke(app, ["compare", str(good), "--check"])
    assert r.exit_code == 0, r.output
    assert r.output.count("PASS ") == 5 and "FAIL" not in r.output and "5 passed, 0 failed" in r.output
    assert "Bonferroni" in r.output and (tmp_path / "c.compare.png").stat().st_size > 10000

    bad = tmp_path / "bad.h5"
    hdf5.write(_scaled_response(grainstress.open(good), 1.15), bad)
    r = CliRunner().invoke(app, ["compare", str(bad), "--check", "-o", str(tmp_path / "bad.png")])
    assert r.exit_code == 1, r.output
    assert "FAIL response G(x, d=48)" in r.output
    r = CliRunner().invoke(app, ["compare", str(bad), "-o", str(tmp_path / "bad.png")])
    assert r.exit_code == 0                      # without --check the verdicts are only printed
