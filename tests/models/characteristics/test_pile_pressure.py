"""The sandpile (eq. ``eps``) and the pressure profile on the characteristics network.

Reading (grainstress/models/characteristics/plan.py): a point of generation n at
its actual place (x, t) = (i + n/2 + ξ, nτ0 + η) holds a grain, and receives
w_g on F_t at its birth, only if |x - x_c| <= c·(t + cap·τ0) (x relative to
the axis, wrapped into [-W/2, W/2)), c = 1/tan φ; the pressure w(x) is F_t
binned on the columns of each generation, as the response is.

Tolerances:

* conservation: per generation the step costs |gap| <= 4ε·N and a restart
  4ε·Σ(|F| before + |F| after), N as in test_force_conservation.py (measured
  there <= 0.84ε); the total of generation n is compared with
  w_g·(points inside in generations 0..n) + W·B0 within the sum of those
  bounds over the generations;
* without disorder the forces travel unchanged along the two characteristics
  (T_R = ½(F_t + F_x/c) of a child is ½ w_g + T_R of its left parent), so
  F_t(i, n) = b(i, n) + ½Σ_{m<n} [b'(i, m) + b'(i + n - m, m)], b the body
  and b' = b + overload on the top generation, counted here from the
  undisordered places; each F_t is a sum of <= 2n + 1 terms, each carried
  through <= n emissions of 3 roundings: |error| <= 8·H·ε·max F_t.  The
  profile is the same in every realisation (its variance over realisations
  is that of the rounding of their mean, <= (4ε·max F_t)²);
* with disorder the network and the speeds are symmetric under x -> 2x_c - x
  (the arching rule is mirrored, the top generation sits on integer x), so
  <w(x)> = <w(2x_c - x)>: every pair of mirror columns agrees within 4.5
  standard errors of their difference (independent errors assumed; the two
  columns are positively correlated, which makes this conservative);
* Warp vs NumPy: as test_warp_matches_numpy.py: 1e-12 relative in float64,
  4·H·ε32 in float32 (the C library's ``tanf`` vs NumPy's differ by an ulp),
  histogram counts within 2; a point within that rounding of the pile's
  surface could change side, which did not occur in these scenes.
"""
import importlib.util
import math

import numpy as np
import pytest

import grainstress
from grainstress.models.characteristics.numpy import pile_inside
from grainstress.models.registry import plan_from_scene

from tests.helpers.characteristics import abs_sums, cscene, generations, sums

W = 64


def pile_scene(delta=0.0, c0=1.0, restart=None, slope=40.0, cap=1, width=W, height=40, **sections):
    return cscene(delta, c0, restart, silo={"width": width, "height": height},
                  pile={"slope_deg": slope, "cap": cap}, **sections)


def inside_direct(scene, n, xi, eta):
    """The pile test written from the geometry: x = i + n/2 + ξ, t = nτ0 + η, |x - x_c| <= c(t + cap τ0)."""
    Wd, m, p = scene.silo.width, scene.model, scene.pile
    c = 1.0 / math.tan(math.radians(p.slope_deg))
    xc = Wd // 2 if p.center is None else p.center
    x = np.arange(Wd) + 0.5 * n + np.asarray(xi, np.float64)
    rel = (x - xc + Wd / 2) % Wd - Wd / 2
    t = n * m.tau0 + np.asarray(eta, np.float64)
    return np.abs(rel) <= c * (t + p.cap * m.tau0) + 1e-9


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("delta,c0,restart", [(0.0, 1.0, None), (0.0, 0.8, None), (0.3, 1.0, 5.0),
                                              (0.6, 0.7, None)],
                         ids=["ordered", "ordered-c0.8", "D0.3-tD5", "D0.6-no-restart"])
def test_vertical_force_is_the_weight_of_the_grains_inside(delta, c0, restart, precision):
    B0 = 0.75
    s = pile_scene(delta, c0, restart, slope=math.degrees(math.atan(1.0 / c0)) - 5.0, cap=2,
                   width=80, height=60, load={"overload": {"kind": "uniform", "B0": B0}},
                   ensemble={"realisations": 5}, run={"backend": "numpy", "precision": precision})
    plan = plan_from_scene(s)
    eps = float(np.finfo(precision).eps)
    R, Wd = 5, s.silo.width
    grains = np.full(R, float(inside_direct(s, 0, 0.0, 0.0).sum()))
    assert grains[0] > 0
    tol = np.zeros(R)
    counts_vary = False
    for n, par, c, ch, arch, restarted in generations(s):
        inside = pile_inside(plan, n + 1, ch.born.xi, ch.born.eta)
        np.testing.assert_array_equal(inside, inside_direct(s, n + 1, ch.born.xi, ch.born.eta))
        grains += inside.sum(axis=1)
        counts_vary |= bool(np.ptp(inside.sum(axis=1)) > 0)
        cc = np.broadcast_to(c, par.xi.shape).astype(np.float64)
        tol += 4 * eps * (abs_sums(par.f[1]) + (np.abs(np.asarray(par.f[0], np.float64)) / cc).sum(axis=1)
                          + abs_sums(*ch.born.f))
        if restarted:
            tol += 4 * eps * (abs_sums(*ch.born.f) + abs_sums(*ch.f))
        gap = sums(ch.f[1]) - (grains + Wd * B0)
        assert (np.abs(gap) <= tol).all(), (n, gap, tol)
        assert (np.abs(sums(ch.f[0])) <= tol).all(), n                  # no horizontal force appears
    if delta == 0.0:
        # the count is the nominal one in every realisation, and it is the plan's nominal mean
        assert not counts_vary
        np.testing.assert_allclose(plan.nominal_means[-1], grains[0] / Wd + B0, rtol=1e-15)
    else:
        assert counts_vary                                               # surface grains come and go


def direct_profile(scene, n):
    """F_t(i, n) of the ordered network by the count along the two characteristics (module docstring)."""
    Wd, wg = scene.silo.width, scene.load.grain_weight
    B0 = scene.load.overload.B0 if scene.load.overload.kind == "uniform" else 0.0
    body = [wg * inside_direct(scene, m, 0.0, 0.0) + (B0 if m == 0 else 0.0) for m in range(n + 1)]
    i = np.arange(Wd)
    ft = wg * inside_direct(scene, n, 0.0, 0.0) + (B0 if n == 0 else 0.0)
    for m in range(n):
        ft = ft + 0.5 * (body[m][i] + body[m][(i + n - m) % Wd])
    return ft


@pytest.mark.parametrize("c0,cap,overload", [(1.0, 0, {"kind": "none"}), (0.8, 3, {"kind": "uniform", "B0": 0.5})])
def test_ordered_pressure_is_the_count_along_the_characteristics(c0, cap, overload):
    H = 50
    s = pile_scene(0.0, c0, None, slope=math.degrees(math.atan(1.0 / c0)) - 3.0, cap=cap, width=90, height=H,
                   load={"overload": overload}, ensemble={"realisations": 3},
                   observe={"depths": [1, 2, 17, 30, H], "pressure": True})
    ds = grainstress.run(s).dataset
    eps = np.finfo(float).eps
    for k, d in enumerate(s.observe.depths):
        n = d - 1
        want = direct_profile(s, n)
        got = ds["pressure_mean"].values[k]
        # column j of generation n holds point i = j - floor(n/2) (its undisordered x = j + h_n)
        got_by_point = got[(np.arange(s.silo.width) + n // 2) % s.silo.width]
        np.testing.assert_allclose(got_by_point, want, rtol=0, atol=8 * H * eps * want.max(), err_msg=f"depth {d}")
        assert (ds["pressure_var"].values[k] <= (4 * eps * want.max()) ** 2).all()   # the same in every realisation
    # the profile's mean is the nominal mean (the histogram's and the guard's normalisation)
    plan = plan_from_scene(s)
    np.testing.assert_allclose(ds["profile_mean"].values, plan.nominal_means, rtol=1e-13)
    np.testing.assert_allclose(ds["pressure_mean"].values.mean(axis=1),
                               [plan.nominal_means[d - 1] for d in s.observe.depths], rtol=1e-13)
    # depth 1 holds the top generation's grains only
    assert ds["pressure_mean"].values[0].sum() == pytest.approx(s.silo.width * plan.nominal_means[0])


def test_disordered_pressure_is_symmetric_about_the_axis():
    H, Wd = 60, 100
    depths = [20, 41, 60]
    s = pile_scene(0.2, 1.0, 5.0, slope=40.0, cap=0, width=Wd, height=H,
                   ensemble={"realisations": 1500, "seed": 11},
                   observe={"depths": depths, "pressure": True, "histogram": {"bins": 20, "u_max": 5.0}})
    ds = grainstress.run(s).dataset
    xc = Wd // 2
    for k, d in enumerate(depths):
        n = d - 1
        mean, sem = ds["pressure_mean"].values[k], ds["pressure_sem"].values[k]
        mirror = (2 * xc - np.arange(Wd) - (n % 2)) % Wd
        z = np.abs(mean - mean[mirror]) / np.sqrt(sem ** 2 + sem[mirror] ** 2 + 1e-300)
        assert z.max() <= 4.5, (d, z.max())
        assert mean[xc] > 0 and sem[xc] > 0                        # disorder: the profile fluctuates
    # the histogram is normalised by the pile's nominal mean: <u> stays near 1
    u = ds["hist_u_mean"].values
    assert np.all(np.abs(u - 1.0) < 0.05), u


def test_pile_scene_effects_and_validation_accept_characteristics():
    s = pile_scene(0.1, 1.0, 5.0, observe={"depths": [4], "pressure": True})
    effects = plan_from_scene(s).effects()
    assert any(e.startswith("sandpile: edge speed 0.595877 columns/row") for e in effects), effects
    assert "pressure profile F_t(x) at depths [4]" in effects


@pytest.mark.parametrize("extra,message", [
    # c = 1/tan(phi) >= c0: slope 50 deg (c = 0.84) against c0 = 1, slope 30 (c = 1.73) against c0 = 2
    ({"pile": {"slope_deg": 50}}, "pile.slope_deg: must be <= 45 (the network's cone, c = 1/tan(phi) >= c0 = 1"),
    ({"model": {"c0": 2.0}, "pile": {"slope_deg": 30}}, "pile.slope_deg: must be <= 26.5651 (the network's cone"),
    ({"pile": {"slope_deg": 10}}, "silo.width: the pile's base spans columns"),
    ({"pile": {"slope_deg": 45, "cap": -1}}, "pile.cap: must be >= 0, got -1"),
    ({"pile": {"slope_deg": 0}}, "pile.slope_deg: must be > 0"),
    ({"observe": {"pressure": True}}, "observe.pressure: needs observe.depths"),
    ({"silo": {"width": 300, "height": 100, "boundary": "open"}, "pile": {"slope_deg": 45}},
     "silo.boundary: a pile sits in an unbounded periodic box"),
    ({"silo": {"width": 300, "height": 100, "boundary": "reflecting"}},
     "silo.boundary: 'reflecting' walls are implemented for model.kind = 'q' only"),
])
def test_pile_bad_input(extra, message):
    extra = dict(extra)
    d = {"silo": {"width": 300, "height": 100}, "ensemble": {"realisations": 1},
         "model": {"kind": "characteristics", "c0": 1.0, "delta": 0.1, **extra.pop("model", {})}, **extra}
    with pytest.raises(grainstress.SceneError) as info:
        grainstress.Scene.from_dict(d)
    assert any(message in p for p in info.value.problems), info.value.problems


@pytest.mark.parametrize("c0,slope", [(1.0, 45.0), (0.5, 60.0), (2.0, 26.5)])
def test_slopes_within_the_network_cone_are_accepted(c0, slope):
    grainstress.Scene.from_dict({"silo": {"width": 400, "height": 100}, "ensemble": {"realisations": 1},
                                 "model": {"kind": "characteristics", "c0": c0, "delta": 0.1},
                                 "pile": {"slope_deg": slope}, "observe": {"depths": [100], "pressure": True}})


# -- Warp against the NumPy reference ---------------------------------------------------------
if importlib.util.find_spec("warp") is not None:
    from tests.models.characteristics.test_warp_matches_numpy import EPS32, compare, devices
    DEVICES = devices()
else:   # pragma: no cover - Warp is a dependency of the project
    DEVICES = []


def warp_scene(precision, delta, height, overload):
    return grainstress.Scene.from_dict({
        "silo": {"width": W, "height": height},
        "model": {"kind": "characteristics", "c0": 0.8, "delta": delta, "restart_depth": 5.0},
        "pile": {"slope_deg": 45.0, "cap": 2},
        "load": {"overload": overload},
        "ensemble": {"realisations": 40, "seed": 3, "batch": 32},
        "observe": {"depths": [1, height // 2, height], "histogram": {"bins": 12, "u_max": 4.0}, "pressure": True,
                    "response": {"depths": [1, height // 2, height], "source": 30, "samples": 2}},
        "run": {"backend": "numpy", "precision": precision}})


@pytest.mark.parametrize("device", DEVICES)
def test_warp_pile_pressure_float64_matches_numpy(device):
    s = warp_scene("float64", 0.5, 41, {"kind": "random", "A0": 0.5, "mean": 1.0})
    ref = grainstress.run(s).dataset
    assert "pressure_mean" in ref
    got = grainstress.run(s, **{"run.backend": "warp", "run.device": device}).dataset
    compare(ref, got, 1e-12, 0)


@pytest.mark.parametrize("device", DEVICES)
def test_warp_pile_pressure_float32_matches_numpy_to_rounding_bound(device):
    H = 40
    s = warp_scene("float32", 0.3, H, {"kind": "uniform", "B0": 0.5})
    ref = grainstress.run(s).dataset
    got = grainstress.run(s, **{"run.backend": "warp", "run.device": device}).dataset
    compare(ref, got, 4 * H * EPS32, 2)
