"""Scenes: validated, frozen, hashable; bad input gets one clear message per problem."""
from typing import get_args

import pytest

import grainstress
from grainstress.scene import SceneError, builtin_scene, builtin_scenes
from grainstress.scene.sections import Model

GOOD = {"silo": {"width": 8, "height": 4}, "ensemble": {"realisations": 2}}
# every model kind of the discriminated union, 'q' first (the tensorial and other kinds follow)
MODEL_KINDS = ", ".join(repr(m.model_fields["kind"].default) for m in get_args(get_args(Model)[0]))


def problems_of(data=None, toml=None):
    with pytest.raises(SceneError) as info:
        if toml is not None:
            grainstress.Scene.from_toml_text(toml)
        else:
            grainstress.Scene.from_dict(data)
    return info.value.problems


def with_(**changes):
    d = {k: dict(v) for k, v in GOOD.items()}
    for dotted, value in changes.items():
        node = d
        *head, last = dotted.split("__")
        for k in head:
            node = node.setdefault(k, {})
        node[last] = value
    return d


BAD = [
    # (id, scene dict, expected message)
    ("width-below-range", with_(silo__width=0), "silo.width: must be >= 2, got 0"),
    ("width-wrong-type", with_(silo__width="wide"), "silo.width: must be an integer, got 'wide'"),
    ("height-float", with_(silo__height=2.5), "silo.height: must be an integer, got 2.5"),
    ("unknown-key", with_(silo__depth=3), "silo.depth: unknown key (not allowed here)"),
    ("unknown-section", {**GOOD, "physics": {}}, "physics: unknown key (not allowed here)"),
    ("unknown-model", with_(model__kind="elastic"), f"model: unknown 'kind' 'elastic'; allowed: {MODEL_KINDS}"),
    ("legs-below-range", with_(model__legs=1), "model.legs: must be >= 2, got 1"),
    ("unknown-q-family", with_(model__q={"family": "gauss"}),
     "model.q: unknown 'family' 'gauss'; allowed: 'uniform', 'power', 'bounded', 'binary', 'fixed', 'arching'"),
    ("q_max-below-1/N", with_(model__legs=3, model__q={"family": "bounded", "q_max": 0.3}),
     "model.q.q_max: must be > 1/N = 0.333333 for N = 3 legs, got 0.3"),
    ("q_max-above-1", with_(model__q={"family": "bounded", "q_max": 1.5}), "model.q.q_max: must be < 1.0, got 1.5"),
    ("gamma-nonpositive", with_(model__q={"family": "power", "gamma": 0}), "model.q.gamma: must be > 0.0, got 0"),
    ("p_arch-out-of-range", with_(model__q={"family": "arching", "p_arch": 1.2}),
     "model.q.p_arch: must be <= 1.0, got 1.2"),
    ("point-outside-silo", with_(load__overload={"kind": "point", "column": 8}),
     "load.overload.column: must be in [0, 7] (silo.width = 8), got 8"),
    ("overload-missing-B0", with_(load__overload={"kind": "uniform"}), "load.overload.B0: is required"),
    ("depth-past-height", with_(observe__depths=[2, 5]),
     "observe.depths[1]: must be in [1, 4] (silo.height = 4), got 5"),
    ("response-depth-past-height", with_(observe__response={"depths": [9]}),
     "observe.response.depths[0]: must be in [1, 4] (silo.height = 4), got 9"),
    ("negative-seed", with_(ensemble__seed=-1), "ensemble.seed: must be >= 0, got -1"),
    ("batch-not-auto", with_(ensemble__batch="big"),
     "ensemble.batch: must be 'auto' or an integer in [1, 16777216], got 'big'"),
    ("precision", with_(run__precision="float16"), "run.precision: must be one of 'float32' or 'float64', got 'float16'"),
    ("rng-unknown", with_(run__rng="mt19937"),
     "run.rng: must be one of 'philox4x32-10' or 'philox4x32-7', got 'mt19937'"),
    ("rng-7-q-only", with_(model={"kind": "three_leg", "p": 0.5}, run__rng="philox4x32-7"),
     "run.rng: 'philox4x32-7' is offered for model.kind = 'q' only so far; use 'philox4x32-10' for "
     "model.kind = 'three_leg'"),
    ("realisations-missing", {"silo": {"width": 8, "height": 4}}, "ensemble: is required"),
    ("outflow-needs-open", with_(observe__outflow=True),
     "observe.outflow: needs silo.boundary = 'open' or 'absorbing' ('periodic' sides lose nothing)"),
    ("name-with-path", {**GOOD, "name": "../../etc/evil"},
     "name: must match ^[A-Za-z0-9][A-Za-z0-9_.-]*$ (letters, digits, '_', '.', '-'; no path separators), "
     "got '../../etc/evil'"),
    ("histogram-needs-depths", with_(observe__histogram={}),
     "observe.histogram: needs observe.depths (the depths at which P(w) is measured)"),
]


@pytest.mark.parametrize("data,message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_names_key_and_allowed_range(data, message):
    assert message in problems_of(data)


def test_every_problem_is_reported_once():
    probs = problems_of(with_(silo__width=0, silo__height=0, ensemble__seed=-5))
    assert probs == ["silo.width: must be >= 2, got 0", "silo.height: must be >= 1, got 0",
                     "ensemble.seed: must be >= 0, got -5"]


def test_malformed_toml_line():
    probs = problems_of(toml="[silo]\nwidth = = 3\n")
    assert len(probs) == 1 and probs[0].startswith("(toml): malformed TOML:") and "line 2" in probs[0]


def test_scene_is_frozen_and_hashable():
    s = grainstress.Scene.from_dict({**GOOD, "observe": {"depths": [1, 2]}})
    with pytest.raises(Exception):
        s.silo.width = 10
    assert isinstance(s.observe.depths, tuple)
    t = grainstress.Scene.from_toml_text(s.to_toml())
    assert t == s and hash(t) == hash(s)
    assert hash(s.replace(**{"silo.width": 9})) != hash(s)


def test_builtin_scenes_load_and_describe_themselves():
    names = builtin_scenes()
    assert "default" in names and all(names.values())
    for name in names:
        assert builtin_scene(name).name == name
