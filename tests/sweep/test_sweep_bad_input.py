"""Bad --vary specs fail before anything runs, with one line naming the key and the allowed form."""
import pytest
from typer.testing import CliRunner

import grainstress
from grainstress.cli import app
from grainstress.runners.sweep import SweepError
from grainstress.runners.sweep_grid import make_axes, parse_vary

from tests.sweep._helpers import scene

FORM = "KEY=START:STOP:N"


@pytest.mark.parametrize("spec, words", [
    ("model.p.p_max", ["'model.p.p_max'", FORM]),
    ("p_max=0.1:1:3", ["'p_max'", "dotted scene key", FORM]),
    ("model.p.p_max=0.1:1.0", ["model.p.p_max", FORM, "'0.1:1.0'"]),
    ("model.p.p_max=0.1:1.0:1", ["model.p.p_max", "N must be an integer >= 2", "'1'"]),
    ("model.p.p_max=0.1:1.0:2.5", ["model.p.p_max", "N must be an integer >= 2"]),
    ("model.p.p_max=a:1.0:3", ["model.p.p_max", "START and STOP must be numbers"]),
    ("model.p.p_max=[]", ["model.p.p_max", "at least one value"]),
    ("model.p.p_max=[0.1, 0.1]", ["model.p.p_max", "distinct"]),
    ("model.p.p_max=[0.1, fast]", ["model.p.p_max", "all numbers, all strings or all booleans"]),
    ("model.p.p_max=[0.1, [0.2]]", ["model.p.p_max", "numbers, strings or booleans"]),
    ("model.p.p_max=[0.1, 0.2", ["model.p.p_max", "end with ']'"]),
    ("model.p.p_max=[0.1, nan]", ["model.p.p_max", "finite"]),
])
def test_malformed_spec_names_key_and_form(spec, words):
    with pytest.raises(SweepError) as err:
        parse_vary(spec)
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


@pytest.mark.parametrize("vary, words", [
    ({"model.p.p_max": [0.5, 1.5]}, ["model.p.p_max=1.5", "model.p.p_max: must be <= 1"]),
    ({"model.p.pmax": [0.5]}, ["model.p.pmax", "unknown key"]),
    ({"model.tan_psi.x": [1.0]}, ["model.tan_psi.x", "model.tan_psi is 1.0", "not a table"]),
    ({"silo.width": [16, 1]}, ["silo.width=1", "silo.width: must be >= 2"]),
])
def test_values_the_scene_refuses_fail_before_any_run(vary, words):
    ran = []
    with pytest.raises(SweepError) as err:
        grainstress.sweep(scene(), vary, on_point=lambda *a: ran.append(a))
    assert ran == []
    msg = str(err.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_a_key_given_twice_or_none_is_refused():
    with pytest.raises(SweepError, match="model.p.p_max: given twice"):
        make_axes([parse_vary("model.p.p_max=[0.5]"), parse_vary("model.p.p_max=0.1:0.2:2")])
    with pytest.raises(SweepError, match="at least one --vary"):
        make_axes({})


def test_ranges_and_lists_parse_as_documented():
    assert parse_vary("model.p.p_max=0.1:1.0:10").values == tuple(round(0.1 * k, 1) for k in range(1, 11))
    assert parse_vary("silo.width=16:64:4").values == (16, 32, 48, 64)            # integer ends, whole steps
    assert parse_vary("silo.width=1:2:3").values == (1.0, 1.5, 2.0)
    assert parse_vary("model.p.p_max=[0.5, 1]").values == (0.5, 1.0)              # one dtype per axis
    assert parse_vary('model.q.family=["uniform", "binary"]').values == ("uniform", "binary")
    assert parse_vary("observe.profile=[true, false]").values == (True, False)


def test_cli_bad_vary_exits_2_with_one_line(tmp_path):
    r = CliRunner().invoke(app, ["sweep", "default", "--vary", "model.q.family=uniform", "-o", str(tmp_path / "s.h5")])
    assert r.exit_code == 2
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and "model.q.family" in lines[0] and FORM in lines[0]
    assert not (tmp_path / "s.h5").exists()
