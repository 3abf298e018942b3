"""The readings of the restart (scene keys ``model.restart``, ``restart_shear``, ``restart_at``; issue 17).

Section ``numerics``: "start afresh with a regular lattice, where the forces are obtained by averaging
over the nearest neighbours belonging to the 'old' lattice".  Each reading is checked here on
hand-built generations (the exact numbers of its rule), for conservation over whole runs, and for the
default given explicitly being the absent key.  Tolerances: exact where the rule is exact in floating
point (weights 0, ½, 1 of a representable value); conservation 1e-13 relative to Σ|F| (a deposit adds
at most a few terms per site, each rounded once).
"""
import numpy as np
import pytest

import grainstress
from grainstress.models.characteristics.numpy import CKernel, Net
from grainstress.models.registry import plan_from_scene

from tests.conftest import make_scene
from tests.helpers.characteristics import abs_sums, generations, sums

W = 12


def cscene(delta, restart_depth=None, model=None, **sections):
    m = {"kind": "characteristics", "c0": 1.0, "delta": delta, **(model or {})}
    if restart_depth is not None:
        m["restart_depth"] = restart_depth
    return make_scene(model=m, **sections)


def kernel(**reading):
    return CKernel(plan_from_scene(cscene(0.3, 2.0, reading, silo={"width": W, "height": 10})))


def net(xi, ft, fx=None, eta=None, n=4, k=None):
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    ft = np.atleast_2d(np.asarray(ft, dtype=float))
    fx = np.zeros_like(ft) if fx is None else np.atleast_2d(np.asarray(fx, dtype=float))
    eta = np.zeros_like(ft) if eta is None else np.atleast_2d(np.asarray(eta, dtype=float))
    return Net(xi, eta, (fx, ft), None, n=n, k=k)


def one_point(i, xi_i, value=1.0):
    xi, ft = np.zeros(W), np.zeros(W)
    xi[i], ft[i] = xi_i, value
    return xi, ft


def test_default_reading_given_explicitly_is_the_absent_key():
    plain = cscene(0.1, restart_depth=5.0)
    explicit = cscene(0.1, 5.0, {"restart": "cic", "restart_shear": "average", "restart_at": "generations"})
    assert explicit == plain and hash(explicit) == hash(plain)
    assert explicit.to_toml() == plain.to_toml()
    assert plan_from_scene(explicit).restart_spec is None


def test_staggered_first_restart_halves_a_point_onto_the_shifted_sites():
    # restart 1 lays the points at ξ = 1/2: a point at ξ = 0 lies half-way between sites i - 1 and i
    k = kernel(restart="cic_staggered")
    xi, ft = one_point(5, 0.0, 3.0)
    new = k.restart(net(xi, ft))
    expect = np.zeros(W)
    expect[4] = expect[5] = 1.5
    np.testing.assert_array_equal(new.f[1][0], expect)
    np.testing.assert_array_equal(new.xi, 0.5)
    np.testing.assert_array_equal(new.k, [1])
    # restart 2 lays them back at ξ = 0: a point at ξ = 1/2 (the new lattice of restart 1) halves again
    xi2, ft2 = one_point(5, 0.5, 3.0)
    again = k.restart(net(xi2, ft2, k=new.k))
    np.testing.assert_array_equal(again.f[1][0], np.where(np.isin(np.arange(W), [5, 6]), 1.5, 0.0))
    np.testing.assert_array_equal(again.xi, 0.0)


@pytest.mark.parametrize("xi_i,site", [(0.4, 5), (0.6, 6), (-0.4, 5), (-0.6, 4), (-0.5, 5), (1.7, 7)])
def test_nearest_conservative_gives_the_whole_force_to_the_nearest_site(xi_i, site):
    k = kernel(restart="nearest_conservative")
    xi, ft = one_point(5, xi_i, 2.5)
    new = k.restart(net(xi, ft, fx=ft * -0.5))
    np.testing.assert_array_equal(new.f[1][0], np.where(np.arange(W) == site, 2.5, 0.0))
    np.testing.assert_array_equal(new.f[0][0], np.where(np.arange(W) == site, -1.25, 0.0))


def test_nearest_takes_the_mean_of_the_nearest_old_point_on_each_side():
    k = kernel(restart="nearest")
    xi = np.array([0.0, 0.3, -0.2, 0.1, 0.45, -0.45, 0.0, 0.2, 0.2, -0.3, 0.1, 0.0])
    ft = np.arange(1.0, W + 1.0)
    new = k.restart(net(xi, ft)).f[1][0]
    x = np.arange(W) + xi                               # positions; ties at the silo's seam do not occur
    for j in range(W):
        if np.any(x == j):                              # an old point exactly on the site: its value alone
            assert new[j] == ft[x == j][0]
            continue
        ext_x = np.concatenate([x - W, x, x + W])
        ext_v = np.concatenate([ft, ft, ft])
        left = ext_v[ext_x < j][np.argmax(ext_x[ext_x < j])]
        right = ext_v[ext_x > j][np.argmin(ext_x[ext_x > j])]
        assert new[j] == 0.5 * (left + right), j


def test_nearest_is_not_conservative():
    # points 4, 5 (force 5 each) bunch at x = 4.45, 4.55: sites 3 and 6 hold an old point each, site 4 sees
    # (3, 4) and site 5 (5, 6): the bunch's 10 becomes 3 + 3
    k = kernel(restart="nearest")
    xi = np.zeros(W)
    xi[4], xi[5] = 0.45, -0.45
    ft = np.ones(W)
    ft[4] = ft[5] = 5.0
    new = k.restart(net(xi, ft)).f[1][0]
    np.testing.assert_array_equal(new[3:7], [1.0, 3.0, 3.0, 1.0])
    assert new.sum() == ft.sum() - 4.0


def test_reset_lays_the_points_with_no_horizontal_force():
    k, k0 = kernel(restart_shear="reset"), kernel()
    rng = np.random.default_rng(0)
    xi, ft, fx = rng.uniform(-0.4, 0.4, W), rng.normal(size=W), rng.normal(size=W)
    new, plain = k.restart(net(xi, ft, fx=fx)), k0.restart(net(xi, ft, fx=fx))
    np.testing.assert_array_equal(new.f[0], 0.0)
    np.testing.assert_array_equal(new.f[1], plain.f[1])          # F_t as the plain deposit, bit for bit


def test_restart_at_depth_waits_for_the_mean_depth_and_keeps_it():
    # t_D = 2a: a realisation with k = 0 restarts once its generation's mean depth n·τ0 + <η> reaches 2a
    k = kernel(restart_at="depth")
    tau0 = k.plan.tau0
    n = 4                                                         # nominal depth 4·τ0 = 2a
    eta = np.array([np.full(W, -0.01), np.full(W, 0.03)])         # means: 1.99a (not yet), 2.03a (due)
    xi = np.array([np.full(W, 0.2), np.full(W, 0.2)])
    ft = np.ones((2, W))
    new = k.restart(net(xi, ft, eta=eta, n=n))
    np.testing.assert_array_equal(new.k, [0, 1])
    np.testing.assert_array_equal(new.xi[0], 0.2)                 # kept as it was
    np.testing.assert_array_equal(new.eta[0], -0.01)
    np.testing.assert_array_equal(new.xi[1], 0.0)                 # re-laid ...
    np.testing.assert_allclose(new.eta[1], 0.03, rtol=1e-15)      # ... at its mean depth
    assert n * tau0 + new.eta[1, 0] >= 2.0
    # with one restart behind it the next is due at 4a: 8·τ0 - 0.03 = 3.97a is not yet, 4.03a is
    later = k.restart(net(xi, ft, eta=np.array([np.full(W, -0.03), np.full(W, 0.03)]), n=8, k=np.array([1, 1])))
    np.testing.assert_array_equal(later.k, [1, 2])


@pytest.mark.parametrize("reading", [{"restart": "cic_staggered"}, {"restart": "nearest_conservative"},
                                     {"restart_shear": "reset"}, {"restart_at": "depth"},
                                     {"restart": "cic_staggered", "restart_at": "depth"}],
                         ids=["staggered", "nearest-conservative", "reset", "depth", "staggered-depth"])
def test_conservative_readings_conserve_F_t_through_every_restart(reading):
    s = cscene(0.3, 2.0, reading, silo={"width": 20, "height": 30}, ensemble={"realisations": 6},
               observe={"response": {"source": 3}})
    restarts = 0
    for n, parents, c, new, arch, restarted in generations(s):
        if not restarted:
            continue
        born = new.born
        tol = 1e-13 * (abs_sums(*born.f, *born.g) + 1.0)
        assert np.all(np.abs(sums(new.f[1]) - sums(born.f[1])) <= tol)
        assert np.all(np.abs(sums(new.g[1]) - sums(born.g[1])) <= tol)
        if reading.get("restart_shear") != "reset":
            assert np.all(np.abs(sums(new.f[0]) - sums(born.f[0])) <= tol)
        restarts += int(np.any(new.xi != born.xi))
    assert restarts >= 5


@pytest.mark.parametrize("key,value,expect", [
    ("restart", "linear", "model.restart: must be one of 'cic', 'cic_staggered', 'nearest' or "
                          "'nearest_conservative', got 'linear'"),
    ("restart_shear", "zero", "model.restart_shear: must be one of 'average' or 'reset', got 'zero'"),
    ("restart_at", "time", "model.restart_at: must be one of 'generations' or 'depth', got 'time'"),
])
def test_bad_restart_reading(key, value, expect):
    with pytest.raises(grainstress.SceneError) as e:
        cscene(0.1, 5.0, {key: value})
    assert e.value.problems == [expect]


def test_a_reading_needs_a_restart_depth():
    with pytest.raises(grainstress.SceneError) as e:
        cscene(0.1, model={"restart": "nearest"})
    assert e.value.problems == ["model.restart: needs model.restart_depth (t_D: without it the network never "
                                "restarts), got 'nearest'"]
