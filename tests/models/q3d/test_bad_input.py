"""Bad input of the 2+1-D q-model: 2D-only options in a 3D scene and 3D-only options in a 2D one are refused
with one line that names the key (and the allowed values or range)."""
import pytest

import grainstress

BASE = {"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 4}}


def problems(**sections):
    d = {**BASE, **sections}
    with pytest.raises(grainstress.SceneError) as err:
        grainstress.Scene.from_dict(d)
    return err.value.problems


Q3 = {"kind": "q3d"}


@pytest.mark.parametrize("sections,key,says", [
    ({"model": {**Q3, "legs": 4}}, "model.legs", "square': 4, 'triangular': 3"),
    ({"model": {**Q3, "bias": {"V0": 0.2}}}, "model.bias", "2D option"),
    ({"model": {**Q3, "lattice": "hexagonal"}}, "model.lattice", "'square' or 'triangular'"),
    ({"model": {**Q3, "q": {"family": "bounded", "q_max": 0.25}}}, "model.q.q_max", "> 1/N = 0.25"),
    ({"model": {**Q3, "lattice": "triangular", "q": {"family": "bounded", "q_max": 0.3}}}, "model.q.q_max",
     "> 1/N = 0.333333"),
    ({"model": Q3, "pile": {"slope_deg": 30.0}}, "pile", "2D rows"),
    ({"model": Q3, "silo": {"width": 16, "height": 8, "boundary": "reflecting"}}, "silo.boundary", "'periodic' or 'open'"),
    ({"model": Q3, "observe": {"depths": [4], "pressure": True}}, "observe.pressure", "2D observable"),
    ({"model": Q3, "silo": {"width": 16, "height": 8, "boundary": "open"}, "observe": {"outflow": True}},
     "observe.outflow", "2D observable"),
    ({"model": Q3, "observe": {"fields": True}}, "observe.fields", "2D observable"),
    ({"model": Q3, "load": {"overload": {"kind": "point", "column": 3}}}, "load.overload", "source_y"),
    ({"model": Q3, "observe": {"depths": [4], "correlation": {"max_lag": 8}}, "silo": {"width": 200, "height": 8}},
     None, None),
    ({"model": Q3, "observe": {"depths": [4], "correlation": {"max_lag": 80}}, "silo": {"width": 200, "height": 8}},
     "observe.correlation.max_lag", "<= 64"),
    ({"model": Q3, "silo": {"width": 5000, "height": 8}}, "silo.width", "<= 4096"),
    ({"model": Q3, "observe": {"response": {"source_y": 16}}}, "observe.response.source_y", "[0, 15]"),
    # the reverse: 2+1-D keys in a 2D scene
    ({"model": {"kind": "q", "lattice": "square"}}, "model.lattice", "unknown key"),
    ({"model": {"kind": "q"}, "observe": {"response": {"source_y": 3}}}, "observe.response.source_y", "2+1-D models"),
    ({"model": {"kind": "three_leg", "p": 0.2}, "observe": {"response": {"source_y": 3}}}, "observe.response.source_y",
     "2+1-D models"),
])
def test_refused_with_the_key(sections, key, says):
    if key is None:                        # the valid neighbour of the case below it
        grainstress.Scene.from_dict({**BASE, **sections})
        return
    got = problems(**sections)
    # every problem names the key; the model's own message is among them (a width past the q3d cap is also
    # past the 32-bit index space of a batch of W x W layers, scene/limits.py, which says so too)
    assert got and all(p.startswith(f"{key}:") for p in got) and any(says in p for p in got), got
    assert len(got) == 1 or key == "silo.width", got


def test_warp_refuses_a_width_that_splits_a_philox_block():
    s = grainstress.Scene.from_dict({**BASE, "silo": {"width": 10, "height": 4}, "model": Q3,
                                     "run": {"backend": "warp", "precision": "float32"}})
    from grainstress.models.registry import resolve

    with pytest.raises(ValueError, match=r"^run.backend: 'warp' does not implement silo.width not a multiple of 4"):
        resolve(s)
    assert resolve(s.replace(**{"run.backend": "auto"}))[0] in ("numpy", "taichi")
