"""The sandpile and Edwards' biased model (section 2.5, eqs. ``eps``, ``epe``, figure ``pep``).

Lattice units: a = half a column (N = 2), one grain per column per row, so
ρ0 = 1/2 per a; bias q± = (1 ± V0 sign x)/2 gives a drift V0 a/row and a bare
diffusion D0 = (1 - V0²)/2 a²/row.  The averaged lattice profile is then the
discrete version of eq. ``epe``: it is compared with the theory module's
solver at that D0, and its limit with eq. ``eps``.
"""
import numpy as np
import pytest

import grainstress
from grainstress.theory import pile_profile_eps, solve_epe


def pile(V0, H, noise=0.0, R=1, slope=45.0):
    W = 2 * H + 20
    s = grainstress.Scene.from_dict({
        "silo": {"width": W, "height": H}, "model": {"q": {"family": "fixed"}, "bias": {"V0": V0, "noise": noise}},
        "pile": {"slope_deg": slope}, "ensemble": {"realisations": R, "seed": 1},
        "observe": {"depths": [H // 2, H], "pressure": True, "profile": False}, "run": {"backend": "auto"}})
    ds = grainstress.run(s).dataset
    xa = 2.0 * (np.arange(W) + 0.5 * ((H - 1) % 2) - W // 2)       # x in units of a
    return xa, ds


def test_pile_weight_exists_only_inside_and_is_conserved():
    xa, ds = pile(0.3, 120)
    p = ds.pressure_mean.sel(pressure_depth=120).values
    assert np.all(p[np.abs(xa) > 119 + 1e-9] == 0.0)                   # nothing outside |x| <= c t
    assert abs(p.sum() - 120 * 121 / 2) < 1e-9 * p.sum()             # one grain per site inside


@pytest.mark.parametrize("V0", [0.2, 0.4])
def test_epe_lattice_profile_matches_the_epe_solver(V0):
    H = 400
    xa, ds = pile(V0, H)
    p = ds.pressure_mean.sel(pressure_depth=H).values / 2.0          # weight per unit a
    sol = solve_epe(np.array([float(H - 1)]), V0, (1 - V0 ** 2) / 2, c=1.0, rho0=0.5, n_cells=1600)
    th = np.interp(np.abs(xa), sol.x[0], sol.w[0])
    inside = p > 0
    # measured 0.5-0.6 % of the maximum (lattice vs finite volumes; the axis site is a kink)
    assert np.abs(p[inside] - th[inside]).max() < 0.015 * th.max()
    # and the D0 -> 0 profile of eq. eps is the envelope: within the smoothing width sqrt(2 D0 t)
    eps = pile_profile_eps(np.abs(xa), H - 1, V0, 1.0, rho0=0.5)
    far = (np.abs(np.abs(xa) - V0 * (H - 1)) > 6 * np.sqrt(H)) & (np.abs(xa) > 6 * np.sqrt(H)) & inside
    assert np.abs(p[far] - eps[far]).max() < 0.02 * eps.max()


def test_pep_dip_central_weight_independent_of_depth_and_inverse_V0_squared():
    centre = {}
    H = 1600                     # >> D0/V0² = 50 rows at V0 = 0.1 (the paper's finite-size caveat)
    for V0 in (0.1, 0.2):
        xa, ds = pile(V0, H)
        mid = np.argmin(np.abs(xa))
        w = {d: ds.pressure_mean.sel(pressure_depth=d).values[mid] for d in (H // 2, H)}
        assert abs(w[H] - w[H // 2]) < 0.02 * w[H]                    # independent of depth (fig. pep, right)
        p = ds.pressure_mean.sel(pressure_depth=H).values
        assert w[H] < 0.25 * p.max()                                   # the dip under the apex
        centre[V0] = w[H]
    slope = np.log(centre[0.2] / centre[0.1]) / np.log(2.0)
    # w(0) = rho0 D0/V0² + O(1/V0) on the lattice (the axis site): -2 at small V0 (fig. pep, left)
    assert -2.1 < slope < -1.6, slope


def test_noise_leaves_the_mean_profile_unchanged():
    # Itô again: the noise has zero mean and each bond is used once, so <w> is the noiseless profile
    xa, quiet = pile(0.3, 80)
    xa, noisy = pile(0.3, 80, noise=0.5, R=400)
    m = noisy.pressure_mean.sel(pressure_depth=80).values
    sem = noisy.pressure_sem.sel(pressure_depth=80).values
    ref = quiet.pressure_mean.sel(pressure_depth=80).values
    on = sem > 0
    assert np.abs((m - ref)[on] / sem[on]).max() < 4.5


@pytest.mark.parametrize("p_arch", [0.3, 0.9])
def test_arching_in_the_sandpile_makes_no_dip_in_the_mean(p_arch):
    """Symmetric arching (binary grains with probability p_arch) keeps <q±> = 1/2: by the Itô
    argument the mean pile profile is the unbiased one for every p_arch, so no dip emerges;
    a dip needs a mean drift V0 sign(x) (Edwards' bias)."""
    H, W = 60, 140
    base = {"silo": {"width": W, "height": H}, "pile": {"slope_deg": 45},
            "observe": {"depths": [H], "pressure": True, "profile": False}, "run": {"backend": "auto"}}
    ref = grainstress.run(grainstress.Scene.from_dict({**base, "model": {"q": {"family": "fixed"}},
                                                       "ensemble": {"realisations": 1}})).dataset
    arch = grainstress.run(grainstress.Scene.from_dict({
        **base, "model": {"q": {"family": "arching", "p_arch": p_arch, "base": {"family": "uniform"}}},
        "ensemble": {"realisations": 600, "seed": 5}})).dataset
    m = arch.pressure_mean.sel(pressure_depth=H).values
    sem = arch.pressure_sem.sel(pressure_depth=H).values
    r = ref.pressure_mean.sel(pressure_depth=H).values
    on = sem > 0
    assert np.abs((m - r)[on] / sem[on]).max() < 4.5
    centre = W // 2
    assert r[centre - 1:centre + 1].max() >= 0.95 * r.max()             # a hump under the apex, not a dip
