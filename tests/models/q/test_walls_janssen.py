"""Silo walls (section 2.5 / Janssen): reflecting walls conserve weight; absorbing walls
carry it away, and the mean weight saturates with depth.

Janssen's law has a saturation length λ ∝ width (wall friction ∝ perimeter).
In the scalar model the weight reaches the walls by diffusion, so λ ∝ width²:
for the slowest mode of the lattice diffusion with absorbing sides
λ ≈ W²/(π² D0) with D0 = 1/8 column²/row (N = 2).  Fixed q is used: the mean
weight obeys the averaged (Itô) equation, i.e. exactly the fixed-q lattice.
"""
import numpy as np
from scipy.optimize import curve_fit

import grainstress


def _run(W, H, boundary, q="fixed", R=1, outflow=False):
    s = grainstress.Scene.from_dict({"silo": {"width": W, "height": H, "boundary": boundary},
                                     "model": {"q": {"family": q}}, "ensemble": {"realisations": R, "seed": 3},
                                     "observe": {"outflow": outflow}, "run": {"backend": "auto"}})
    return grainstress.run(s).dataset


def test_reflecting_walls_conserve_weight_exactly():
    ds = _run(12, 300, "reflecting", q="uniform", R=64)
    np.testing.assert_allclose(ds.profile_mean.values, ds.depth.values, rtol=1e-12)


def test_absorbing_walls_janssen_saturation_length_grows_as_width_squared():
    lams, sats = [], []
    widths = [8, 16, 32]
    for W in widths:
        H = int(4 * 0.81 * W * W) + 50
        ds = _run(W, H, "absorbing", outflow=True)
        d, w = ds.depth.values.astype(float), ds.profile_mean.values
        (sat, lam), _ = curve_fit(lambda x, s, l: s * (1 - np.exp(-x / l)), d, w, p0=(w[-1], H / 4))
        lams.append(lam)
        sats.append(sat)
        # the walls carry what the column does not: injected = held + carried away
        carried = ds.outflow_mean.sum("side").values.cumsum()
        np.testing.assert_allclose(w[1:] * W + carried, d[1:] * W, rtol=1e-10)
    slope_lam = np.polyfit(np.log(widths), np.log(lams), 1)[0]
    slope_sat = np.polyfit(np.log(widths), np.log(sats), 1)[0]
    # diffusive escape: lambda ∝ W² and w_sat ∝ W² (Janssen: both ∝ W); fit residual of the
    # one-exponential form and the lattice corrections at W = 8 stay below 0.15 in the exponent
    assert abs(slope_lam - 2.0) < 0.15, lams
    assert abs(slope_sat - 2.0) < 0.15, sats
    np.testing.assert_allclose(lams[-1], 32 ** 2 / (np.pi ** 2 / 8), rtol=0.15)
