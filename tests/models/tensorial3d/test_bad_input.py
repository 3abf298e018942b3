"""Bad input to a 2+1-D tensorial scene gets one line naming the key and what is allowed."""
import pytest

from grainstress import Scene, SceneError

BASE = {"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 2}}
T3 = {"kind": "three_leg_3d", "p": 0.2}


def problems(**sections) -> list[str]:
    with pytest.raises(SceneError) as err:
        Scene.from_dict({**BASE, **sections})
    return err.value.problems


@pytest.mark.parametrize("model,line", [
    ({**T3, "spread_x": 0.5}, "model.spread_x: not a key of model.kind = 'three_leg_3d': the 2+1-D model's "
                              "horizontal spread is model.spread_h"),
    ({"kind": "random_symmetric_3d", "c0": 0.5, "corr_rows": 4}, "model.corr_rows: not a key of model.kind = "
                                                                 "'random_symmetric_3d': noise blocks are a 2D option"),
    ({**T3, "legs": 4}, "model.legs: not a key of model.kind = 'three_leg_3d': the lattice sets the legs"),
    ({"kind": "random_symmetric_3d", "c0": 0.5, "distribution": "gaussian"}, "model.distribution: not a key"),
    ({**T3, "lattice": "hexagonal"}, "model.lattice: must be one of 'square' or 'triangular', got 'hexagonal'"),
    ({**T3, "p": 1.2}, "model.p.value: must be <= 1.0, got 1.2"),
    ({"kind": "three_leg_3d", "p": {"kind": "uniform", "p_max": -0.1}}, "model.p.p_max: must be >= 0.0, got -0.1"),
    ({"kind": "random_symmetric_3d", "c0": 0.5, "spread_h": 2.0}, "model.spread_h: must be <= 1.0, got 2.0"),
], ids=["spread_x", "corr_rows", "legs", "distribution", "lattice", "p", "p_max", "spread_h"])
def test_model_keys(model, line):
    assert any(p.startswith(line) for p in problems(model=model)), problems(model=model)


@pytest.mark.parametrize("sections,line", [
    ({"pile": {"slope_deg": 30}}, "pile: sandpiles are built on 2D rows"),
    ({"observe": {"pressure": True, "depths": [4]}}, "observe.pressure: is a 2D observable"),
    ({"silo": {"width": 16, "height": 8, "boundary": "open"}, "observe": {"outflow": True}},
     "observe.outflow: is a 2D observable"),
    ({"observe": {"fields": True}}, "observe.fields: is a 2D observable"),
    ({"load": {"overload": {"kind": "point", "column": 3}}}, "load.overload: a point overload names one column"),
    ({"silo": {"width": 16, "height": 8, "boundary": "reflecting"}}, "silo.boundary: 'reflecting' walls are"),
    ({"silo": {"width": 5000, "height": 8}}, "silo.width: must be <= 4096 for model.kind = 'three_leg_3d'"),
    ({"silo": {"width": 200, "height": 8}, "observe": {"depths": [4], "correlation": {"max_lag": 65}}},
     "observe.correlation.max_lag: must be <= 64"),
    ({"observe": {"response": {"source_y": 16}}}, "observe.response.source_y: must be in [0, 15]"),
    ({"run": {"rng": "philox4x32-7"}}, "run.rng: 'philox4x32-7' is offered for model.kind = 'q' only"),
], ids=["pile", "pressure", "outflow", "fields", "point-overload", "walls", "width", "max_lag", "source_y", "rng"])
def test_two_d_only_options_are_refused_by_key(sections, line):
    got = problems(model=T3, **sections)
    # the model's own line is among them; a width past the cap is also past the 32-bit index space of a
    # batch of W x W layers (scene/limits.py), which names the same key
    key = line.split(":")[0]
    assert any(p.startswith(line) for p in got) and all(p.startswith(f"{key}:") for p in got), got
    assert len(got) == 1 or key == "silo.width", got


def test_a_2d_scene_refuses_the_3d_keys():
    assert problems(model={"kind": "three_leg", "p": 0.2}, observe={"response": {"source_y": 3}})[0].startswith(
        "observe.response.source_y: only 2+1-D models (model.kind = ")
    assert problems(model={"kind": "three_leg", "p": 0.2, "lattice": "square"}) == [
        "model.lattice: unknown key (not allowed here)"]
    assert problems(model={"kind": "random_symmetric", "c0": 0.5, "sigma": 0.1, "spread_h": 0.5}) == [
        "model.spread_h: unknown key (not allowed here)"]
