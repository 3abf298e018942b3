"""Bad input for the tensorial model keys gets one clear ``key.path: must ..., got X`` line."""
import pytest

import grainstress
from grainstress.scene import SceneError

GOOD = {"silo": {"width": 8, "height": 4}, "ensemble": {"realisations": 2}}


def problems(model, **extra):
    with pytest.raises(SceneError) as info:
        grainstress.Scene.from_dict({**GOOD, "model": model, **extra})
    return info.value.problems


RAND = {"kind": "random", "mean": 0.5, "sigma": 0.1}
BAD = [
    ("p-above-1", {"kind": "three_leg", "p": 1.3}, "model.p.value: must be <= 1.0, got 1.3"),
    ("p_max-negative", {"kind": "three_leg", "p": {"kind": "uniform", "p_max": -0.1}},
     "model.p.p_max: must be >= 0.0, got -0.1"),
    ("p-missing", {"kind": "three_leg"}, "model.p: is required"),
    ("tan_psi-zero", {"kind": "three_leg", "p": 0.2, "tan_psi": 0}, "model.tan_psi: must be > 0.0, got 0"),
    ("eta-missing", {"kind": "de_gennes"}, "model.eta: is required"),
    ("unknown-distribution", {"kind": "de_gennes", "eta": {**RAND, "distribution": "gauss"}},
     "model.eta.distribution: must be one of 'uniform', 'gaussian', 'angle' or 'band', got 'gauss'"),
    ("unknown-coefficient-kind", {"kind": "de_gennes", "eta": {"kind": "noisy", "mean": 0.5}},
     "model.eta: unknown 'kind' 'noisy'; allowed: 'constant', 'random', 'side'"),
    ("sigma-negative", {"kind": "random_symmetric", "c0": 0.5, "sigma": -0.2}, "model.sigma: must be >= 0.0, got -0.2"),
    ("angle-delta-1", {"kind": "random_symmetric", "c0": 0.2, "sigma": 1.0, "distribution": "angle"},
     "model.sigma: must be < 1 for distribution = 'angle' (theta = ±sigma·pi/4 must stay inside ±pi/4), got 1.0"),
    ("zero-mean-needs-scale", {"kind": "de_gennes", "eta": 0.5, "mu": {"kind": "random", "mean": 0.0, "sigma": 0.1}},
     "model.mu.scale: must be given when model.mu.mean = 0 (sigma is relative to the mean unless a scale is "
     "given), got none"),
    ("clip-without-gaussian", {"kind": "de_gennes", "eta": {**RAND, "clip": 2.0}},
     "model.eta.clip: only applies to distribution = 'gaussian', got distribution = 'uniform'"),
    ("shares-a-constant", {"kind": "de_gennes", "eta": {**RAND, "shares": "mu"}},
     "model.eta.shares: must name a random coefficient that draws its own noise, got 'mu' (kind 'constant')"),
    ("shares-unknown", {"kind": "de_gennes", "eta": {**RAND, "shares": "nu"}},
     "model.eta.shares: must be one of 'eta', 'eta_prime', 'mu' or 'mu_prime', got 'nu'"),
    ("side-centre-outside", {"kind": "de_gennes", "eta": 0.5, "mu": {"kind": "side", "value": 0.1, "centre": 8}},
     "model.mu.centre: must be in [0, 7] (silo.width = 8), got 8"),
    ("double-scalar-spreads", {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.1, "sigma2": 0.1, "spread_t": 0.8},
     "model.spread_x: must equal model.spread_t = 0.8 (the double-scalar decoupling of eq. msc1 is exact on the "
     "lattice only then), got 1.0"),
    ("corr-columns-wide", {"kind": "random_symmetric", "c0": 0.5, "sigma": 0.1, "corr_columns": 9},
     "model.corr_columns: must be <= silo.width = 8, got 9"),
    ("spread-above-1", {"kind": "de_gennes", "eta": 0.5, "spread_t": 1.5}, "model.spread_t: must be <= 1.0, got 1.5"),
    ("unknown-key", {"kind": "mu_model", "c0": 0.5, "sigma": 0.1, "mu": 0.3},
     "model.mu: unknown key (not allowed here)"),
    ("legs-on-tensorial", {"kind": "three_leg", "p": 0.5, "legs": 3}, "model.legs: unknown key (not allowed here)"),
    ("unstable-mean", {"kind": "de_gennes", "eta": 2.0},
     "model: unstable lattice scheme at the mean coefficients: needs (tau/a)*c <= sqrt(d) (von Neumann; "
     "Lax-Friedrichs c*tau/a <= 1 for d = 1), i.e. c = |mu + mu_prime|/2 + sqrt(((mu - mu_prime)/2)^2 + "
     "eta*eta_prime) <= sqrt(1)*tan_psi = 1, got c = 1.41421356237 at eta = 2, eta_prime = 1, mu = 0, mu_prime = 0"),
    ("elliptic", {"kind": "de_gennes", "eta": -0.2},
     "model: unstable lattice scheme at the mean coefficients: needs real characteristic speeds, ((mu - mu_prime)/2)^2 "
     "+ eta*eta_prime >= 0 (otherwise the equations are elliptic and no row-marching scheme is stable), got -0.2 at "
     "eta = -0.2, eta_prime = 1, mu = 0, mu_prime = 0"),
]


@pytest.mark.parametrize("model,message", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_tensorial_input_names_key_and_allowed_range(model, message):
    assert message in problems(model), problems(model)


def test_tensorial_scene_round_trips_through_toml_and_hashes():
    s = grainstress.Scene.from_dict({**GOOD, "model": {
        "kind": "de_gennes", "eta": {"kind": "random", "mean": 0.4, "sigma": 0.2, "distribution": "gaussian"},
        "eta_prime": 1.0, "mu": {"kind": "side", "value": 0.1}, "corr_rows": 2}})
    t = grainstress.Scene.from_toml_text(s.to_toml())
    assert t == s and hash(t) == hash(s) and t.model.mu.kind == "side"


def test_backend_without_a_tensorial_kernel_is_refused(monkeypatch):
    from grainstress.models import registry
    s = grainstress.Scene.from_dict({**GOOD, "model": {"kind": "three_leg", "p": 0.5},
                                     "run": {"backend": "taichi", "device": "cpu"}})
    for backend in ("warp", "taichi"):
        monkeypatch.delitem(registry.MODELS["three_leg"].kernels, backend)
    with pytest.raises(ValueError, match="run.backend: 'taichi' has no kernel for model.kind = 'three_leg'"):
        registry.resolve(s)
    assert registry.resolve(s.replace(**{"run.backend": "auto"})) == ("numpy", "cpu")
