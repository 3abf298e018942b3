"""The FPA texture (section 4, μ·sign(x), refs. [WCCB, FPA]) makes the pressure dip under the
apex of a sandpile; without texture the 2D wave equation under a 45° pile gives a flat core.

de Gennes model, η = c0² = 0.36, η' = 1, μ' = 0, μ = μ0·sign(x - x_c), in a pile of slope 45°
(height 120, one grain per site).  Deterministic: the profiles are exact lattice results, and the
stated margins are the measured contrasts (center against the maximum: 0.82 for μ0 = -0.3,
flat to 1 % for μ0 = 0, a hump for μ0 = +0.3) with room for nothing but rounding.
"""
import numpy as np
import pytest

import grainstress

H = 120
W = 2 * H + 20


def profile(mu0):
    model = {"kind": "de_gennes", "eta": 0.36, "tan_psi": 1.0}
    if mu0:
        model["mu"] = {"kind": "side", "value": mu0}
    s = grainstress.Scene.from_dict({"silo": {"width": W, "height": H}, "model": model, "pile": {"slope_deg": 45},
                                     "ensemble": {"realisations": 1},
                                     "observe": {"depths": [H], "pressure": True, "profile": False},
                                     "run": {"backend": "auto"}})
    p = grainstress.run(s).dataset.pressure_mean.sel(pressure_depth=H).values
    assert abs(p.sum() - H * H) < 1e-9 * H * H          # every grain of the pile is on the base
    return p[:-1] + p[1:]                                 # sum the two sub-lattices (staggered mode)


def test_FPA_texture_gives_the_pressure_dip_under_the_apex():
    ps = profile(-0.3)
    c = W // 2
    assert ps[c] < 0.85 * ps.max()
    assert ps[c] == pytest.approx(ps[c - 1: c + 1].min(), rel=0.02)      # the minimum sits at the apex
    np.testing.assert_allclose(ps[c - 50: c], ps[c + 50: c: -1][:50], rtol=0.02)   # symmetric


def test_no_texture_flat_core_and_opposite_texture_hump():
    c = W // 2
    flat = profile(0.0)
    core = flat[c - 50: c + 50]
    assert np.ptp(core) < 0.01 * core.mean()
    hump = profile(0.3)
    assert hump[c - 1: c + 2].max() > 1.05 * hump[c - 50]
