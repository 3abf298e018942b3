"""The built-in scenes (grainstress/scene/builtin/*.toml): the paper's cases by name.  Every one
validates, is named after its file, has a one-line description whose equation citations are the
published numbers, and runs at a CI size (an override of its realisations and, for the large
silos, of its size); ``grainstress show NAME`` prints a TOML that reads back to the same scene."""
from __future__ import annotations

import re

import numpy as np
import pytest
from typer.testing import CliRunner

from grainstress import Scene, run
from grainstress.cli import app
from grainstress.scene import builtin_scene, builtin_scene_text, builtin_scenes
from grainstress.paper.equations import number

NAMES = sorted(builtin_scenes())
# the paper's cases that must be there (the report's figures and the main cases of the issue)
REQUIRED = {"default", "q-binary", "q-bounded", "q-power", "three-leg-pM1", "three-leg-pM05", "green", "pep",
            "fpa-pile", "walls-absorbing", "walls-reflecting", "characteristics", "repscalar", "CFCfig", "CSCfig",
            "Gwdfig", "Gsdfig-critical", "Gsdfig-bound", "Cvectfig"}
# CI size: 32 realisations (one granule) on NumPy; the large silos also get smaller and shallower
CI = {"ensemble.realisations": 32, "run.backend": "numpy"}
SMALLER = {
    "default": {"silo.width": 64, "silo.height": 64, "observe.depths": [16, 64], "observe.response.depths": [16, 64]},
    "q-binary": {"silo.width": 64, "silo.height": 128, "observe.depths": [64, 128]},
    "q-bounded": {"silo.width": 64, "silo.height": 128, "observe.depths": [128]},
    "q-power": {"silo.width": 64, "silo.height": 128, "observe.depths": [128]},
    "characteristics": {"silo.width": 64, "silo.height": 100, "observe.depths": [99, 100]},
    "walls-absorbing": {"silo.height": 128, "observe.depths": [64, 128]},
    "walls-reflecting": {"silo.height": 128, "observe.depths": [32, 128]},
    "three-leg-pM1": {"silo.width": 64, "silo.height": 64, "observe.depths": [64]},
    "three-leg-pM05": {"silo.width": 64, "silo.height": 64, "observe.depths": [64]},
    "Cvectfig": {"silo.width": 128, "silo.height": 41, "observe.depths": [21, 41], "observe.correlation.max_lag": 40},
}


def test_the_papers_cases_are_built_in():
    assert REQUIRED <= set(NAMES), sorted(REQUIRED - set(NAMES))


@pytest.mark.parametrize("name", NAMES)
def test_builtin_scene_validates_is_named_after_its_file_and_cites_published_numbers(name):
    scene = builtin_scene(name)
    assert scene.name == name
    desc = scene.description
    assert desc and "\n" not in desc.strip() and len(desc) < 300
    for num, label in re.findall(r"eqs?\. \((\d+)\) \[([^\]]+)\]", desc):
        assert number(label) == int(num), (label, num)


@pytest.mark.parametrize("name", NAMES)
def test_builtin_scene_runs_at_ci_size(name):
    scene = builtin_scene(name)
    small = scene.replace(**{**CI, **SMALLER.get(name, {}),
                             "ensemble.realisations": min(32, scene.ensemble.realisations)})
    res = run(small)
    assert res.completed == small.ensemble.realisations
    ds = res.dataset
    means = [v for v in ds.data_vars if v.endswith("_mean")]
    assert means, f"{name} observes nothing"
    for v in means:                        # every statistic is a number (the guard also checks the state)
        assert np.isfinite(ds[v].values).all(), v
    if scene.silo.boundary == "periodic" and "profile_mean" in ds and scene.pile is None:
        # periodic sides conserve the weight row by row: <w>_d = the nominal mean, to rounding (1e-12 rel.)
        np.testing.assert_allclose(ds.profile_mean.values, res.plan.nominal_means, rtol=1e-12)


def test_show_prints_the_toml_that_reads_back_to_the_scene():
    r = CliRunner().invoke(app, ["show", "green"])
    assert r.exit_code == 0, r.output
    assert r.output == builtin_scene_text("green")
    assert Scene.from_toml_text(r.output) == builtin_scene("green")


def test_show_of_an_unknown_name_lists_the_builtin_names():
    r = CliRunner().invoke(app, ["show", "no-such-scene"])
    assert r.exit_code == 2
    assert "no built-in scene 'no-such-scene'" in r.output and "green" in r.output


def test_scenes_lists_every_builtin_with_its_description():
    r = CliRunner().invoke(app, ["scenes"])
    assert r.exit_code == 0
    lines = r.output.strip().splitlines()
    assert [line.split()[0] for line in lines] == NAMES
    assert all(len(line.split(None, 1)) == 2 for line in lines)      # every one has a description
