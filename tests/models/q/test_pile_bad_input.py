"""Bad input for the section 2.5 keys: each problem named with its allowed range."""
import pytest

import grainstress

BASE = {"silo": {"width": 300, "height": 100}, "ensemble": {"realisations": 1}}


@pytest.mark.parametrize("extra,message", [
    ({"pile": {"slope_deg": 60}}, "pile.slope_deg: must be <= 45 (the lattice cone"),
    ({"pile": {"slope_deg": 30}, "model": {"q": {"family": "fixed"}, "bias": {"V0": 0.9, "noise": 0.2}}},
     "model.bias: V0 + noise must be <= 1"),
    # V0 >= c: in lattice units c >= 1 (the cone) and V0 < 1, so V0 >= c is refused as V0 >= 1
    ({"pile": {"slope_deg": 45}, "model": {"q": {"family": "fixed"}, "bias": {"V0": 1.2}}},
     "model.bias.V0: must be < 1.0, got 1.2"),
    ({"model": {"legs": 3, "q": {"family": "fixed"}, "bias": {"V0": 0.2}}}, "model.bias: Edwards' biased model is"),
    ({"model": {"q": {"family": "uniform"}, "bias": {"V0": 0.2}}}, "model.q: with model.bias the disorder is"),
    ({"pile": {"slope_deg": 10}}, "silo.width: the pile's base spans columns"),
    ({"pile": {"slope_deg": 45, "cap": -1}}, "pile.cap: must be >= 0, got -1"),
    ({"silo": {"width": 8, "height": 4, "boundary": "sticky"}}, "silo.boundary: must be one of"),
    ({"observe": {"pressure": True}}, "observe.pressure: needs observe.depths"),
    ({"silo": {"width": 8, "height": 4, "boundary": "reflecting"}, "model": {"kind": "three_leg", "p": 0.2}},
     "silo.boundary: 'reflecting' walls are implemented for model.kind = 'q' only"),
])
def test_pile_and_wall_bad_input(extra, message):
    d = {**BASE, **extra}
    with pytest.raises(grainstress.SceneError) as info:
        grainstress.Scene.from_dict(d)
    assert any(message in p for p in info.value.problems), info.value.problems


def test_gpu_backends_take_pile_scenes_and_refuse_only_what_they_lack(monkeypatch):
    from grainstress.backends import select
    from grainstress.models import registry
    s = grainstress.Scene.from_dict({**BASE, "pile": {"slope_deg": 45}, "run": {"backend": "warp", "device": "cpu"}})
    plain = grainstress.Scene.from_dict({**BASE, "run": {"backend": "auto"}})
    assert registry.resolve(s) == ("warp", "cpu")
    # auto chooses for a pile what it chooses for a plain scene
    assert registry.resolve(s.replace(**{"run.backend": "auto", "run.device": "auto"})) == registry.resolve(plain)
    # a backend without the effect is refused, naming the scene key, and auto passes it over
    monkeypatch.setitem(registry.MODELS["q"].features, "warp", set())
    with pytest.raises(ValueError, match="'warp' does not implement pile; use one of numpy, taichi"):
        registry.resolve(s)
    monkeypatch.setattr(select, "cuda_present", lambda: True)
    assert registry.resolve(s.replace(**{"run.backend": "auto", "run.device": "auto"})) == ("taichi", "cuda")
