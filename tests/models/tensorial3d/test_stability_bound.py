"""The von Neumann bound of the 2+1-D scheme, (τ/a)²·η <= d_t/4 + d_h·q_min, and scene validation enforcing it.

``models/tensorial3d/stability.py`` derives the bound from the modes of small κ (q_min = 1/4 on the
square star, at the diagonals; 3/8 on the triangular one) and states that it is also sufficient.
Checked here against the amplification matrix itself, max over a κ grid of |λ(M(κ))|: at the
bound it is 1 to rounding (1e-12: eigenvalues of 3×3 complex matrices), 1 % above it exceeds 1 by
more than 1e-6 (the excess grows as the square of the distance to the bound at the worst small κ,
~1e-5 at 1 %); the three-leg rule is inside the bound for every p and ψ.  Validation refuses a scene
outside it, naming the key and printing the bound.
"""
import math

import pytest

from grainstress import Scene, SceneError
from grainstress.formulae.layer_stars import STARS
from grainstress.models.tensorial3d import stability

SPREADS = [(1.0, 1.0), (0.4, 1.0), (1.0, 0.3), (0.2, 0.7), (0.0, 1.0)]


@pytest.mark.parametrize("lattice", ["square", "triangular"])
@pytest.mark.parametrize("spreads", SPREADS, ids=[f"dt{a}-dh{b}" for a, b in SPREADS])
def test_closed_form_bound_is_the_spectral_radius_bound(lattice, spreads):
    dt, dh = spreads
    tan_psi = 0.8
    eta = stability.bound(STARS[lattice], dt, dh) * tan_psi ** 2
    assert stability.spectral_radius(lattice, dt, dh, eta, tan_psi, points=61) <= 1.0 + 1e-12
    assert stability.spectral_radius(lattice, dt, dh, 1.01 * eta, tan_psi, points=61) > 1.0 + 1e-6
    assert stability.violation(lattice, eta, tan_psi, dt, dh) is None
    assert stability.violation(lattice, 1.01 * eta, tan_psi, dt, dh) is not None


@pytest.mark.parametrize("lattice", ["square", "triangular"])
@pytest.mark.parametrize("p", [0.0, 0.3, 1.0])
def test_three_leg_rule_is_stable_for_every_p(lattice, p):
    for tan_psi in (0.3, 1.0, 4.0):
        eta = 0.5 * (1.0 - p) * tan_psi ** 2
        assert stability.violation(lattice, eta, tan_psi, 1.0 - p, 1.0) is None
        assert stability.spectral_radius(lattice, 1.0 - p, 1.0, eta, tan_psi, points=61) <= 1.0 + 1e-12


def _scene(model):
    return Scene.from_dict({"silo": {"width": 16, "height": 8}, "ensemble": {"realisations": 2}, "model": model})


def test_validation_refuses_a_cone_beyond_the_bound_with_the_bound_in_the_message():
    # square star, d_t = d_h = 1: c0 <= tan ψ/√2; triangular: c0 <= tan ψ·√(5/8)
    for lattice, limit in (("square", 1.0 / math.sqrt(2.0)), ("triangular", math.sqrt(0.625))):
        ok = _scene({"kind": "random_symmetric_3d", "lattice": lattice, "c0": 0.9 * limit, "tan_psi": 0.9})
        assert ok.model.c0 == pytest.approx(0.9 * limit)
        with pytest.raises(SceneError) as err:
            _scene({"kind": "random_symmetric_3d", "lattice": lattice, "c0": 0.91 * limit, "tan_psi": 0.9})
        msg = str(err.value)
        assert "model.c0: unstable lattice scheme at the mean coefficients" in msg
        assert f"= {0.9 * limit:.6g}" in msg and "spread_t/4 + spread_h*q_min" in msg


def test_validation_refuses_noise_whose_extremes_break_the_bound():
    base = {"kind": "random_symmetric_3d", "lattice": "square", "c0": 0.6, "tan_psi": 1.0}
    _scene({**base, "sigma": 0.2})                      # 0.36·(1 + 0.346) = 0.485 <= 0.5
    with pytest.raises(SceneError, match=r"model.sigma: unstable lattice scheme at the largest eta .* 0\.707107"):
        _scene({**base, "sigma": 0.25})                 # 0.36·(1 + 0.433) = 0.516 > 0.5
    with pytest.raises(SceneError, match=r"model.sigma: unstable lattice scheme at the least eta .*eta >= 0"):
        _scene({**base, "c0": 0.3, "sigma": 0.7})       # η = 0.09·(1 - 1.21) < 0: elliptic


def test_spreads_lower_the_bound():
    m = {"kind": "random_symmetric_3d", "lattice": "square", "c0": 0.55, "tan_psi": 1.0}
    _scene(m)
    with pytest.raises(SceneError, match=r"tan_psi\*sqrt\(0\.3\) = 0\.547723"):
        _scene({**m, "spread_t": 0.2, "spread_h": 1.0})   # (0.2/4 + 1/4) = 0.3


def test_three_leg_scenes_are_never_refused_for_stability():
    for lattice in ("square", "triangular"):
        for p in (0.0, 1.0, {"kind": "uniform", "p_max": 1.0}):
            _scene({"kind": "three_leg_3d", "lattice": lattice, "p": p, "tan_psi": 3.0})
