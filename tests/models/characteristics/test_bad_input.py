"""Scene validation of model.kind = "characteristics": one ``key.path: must ..., got X`` line per problem."""
import pytest

import grainstress

BASE = {"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 4}}


def problems(model=None, **sections):
    d = {**BASE, "model": {"kind": "characteristics", "delta": 0.1, **(model or {})}}
    for k, v in sections.items():
        d[k] = {**d.get(k, {}), **v}
    with pytest.raises(grainstress.SceneError) as e:
        grainstress.Scene.from_dict(d)
    return e.value.problems


@pytest.mark.parametrize("model,expect", [
    ({"restart_depth": -1.0}, "model.restart_depth: must be > 0.0, got -1.0"),
    ({"restart_depth": 0.0}, "model.restart_depth: must be > 0.0, got 0.0"),
    ({"restart_depth": 0.1}, "model.restart_depth: must be >= a/(4 c0) = 0.25 so that a restart comes after at "
                             "least one generation (one generation is a/(2 c0) = 0.5 deep), got 0.1"),
    ({"delta": 1.0}, "model.delta: must be < 1.0, got 1.0"),
    ({"delta": 1.5}, "model.delta: must be < 1.0, got 1.5"),
    ({"delta": -0.1}, "model.delta: must be >= 0.0, got -0.1"),
    ({"c0": 0.0}, "model.c0: must be > 0.0, got 0.0"),
    ({"c0": -2.0}, "model.c0: must be > 0.0, got -2.0"),
    ({"c0": "fast"}, "model.c0: must be a number, got 'fast'"),
    ({"delta": None}, "model.delta: must be a number, got None"),
    ({"tan_psi": 1.0}, "model.tan_psi: unknown key (not allowed here)"),
], ids=["tD-negative", "tD-zero", "tD-below-one-generation", "delta-1", "delta-above-1", "delta-negative",
        "c0-zero", "c0-negative", "c0-string", "delta-null", "unknown-key"])
def test_bad_model_keys(model, expect):
    assert problems(model) == [expect]


def test_delta_is_required():
    d = {**BASE, "model": {"kind": "characteristics"}}
    with pytest.raises(grainstress.SceneError) as e:
        grainstress.Scene.from_dict(d)
    assert e.value.problems == ["model.delta: is required"]


def test_every_problem_is_listed_at_once():
    got = problems({"delta": 2.0, "c0": -1.0, "restart_depth": -3.0})
    assert got == ["model.c0: must be > 0.0, got -1.0", "model.delta: must be < 1.0, got 2.0",
                   "model.restart_depth: must be > 0.0, got -3.0"]


@pytest.mark.parametrize("sections,expect", [
    ({"silo": {"boundary": "open"}},
     "silo.boundary: must be 'periodic' for model.kind = 'characteristics' (the network of figure carac wraps "
     "around), got 'open'"),
    ({"observe": {"depths": [2], "correlation": {"max_lag": 2}}},
     "observe.correlation: is not measured by model.kind = 'characteristics', got a [observe.correlation] table"),
    ({"observe": {"fields": True}}, "observe.fields: is not stored by model.kind = 'characteristics', got true"),
    ({"observe": {"response": {"source": 16}}},
     "observe.response.source: must be in [0, 15] (silo.width = 16), got 16"),
    ({"observe": {"histogram": {}}},
     "observe.histogram: needs observe.depths (the depths at which P(w) is measured)"),
], ids=["open-sides", "correlation", "fields", "source-outside", "histogram-without-depths"])
def test_cross_checks(sections, expect):
    assert expect in problems(**sections)


def test_good_scene_round_trips_through_toml():
    s = grainstress.Scene.from_dict({**BASE, "model": {"kind": "characteristics", "delta": 0.1, "c0": 0.8,
                                                       "restart_depth": 10.0}})
    assert s.model.restart_generations == 16 and s.model.tau0 == pytest.approx(0.625)
    assert grainstress.Scene.from_toml_text(s.to_toml()) == s
    assert hash(grainstress.Scene.from_toml_text(s.to_toml())) == hash(s)
    never = grainstress.Scene.from_dict({**BASE, "model": {"kind": "characteristics", "delta": 0.0}})
    assert never.model.restart_generations == 0
