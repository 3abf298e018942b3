"""The construction rule of the network (figure ``reseau``): crossings of characteristics, and local arching.

(a) A child sits where the right-going characteristic of its left parent
(dx/dt = +c') meets the left-going one of its right parent (dx/dt = -c'').
(b) When the cones do not intersect (the crossing lies before the later
parent) the child coincides with the later parent: "we then impose x = x''
and t = t''" (the later parent is (x'', t'') in the figure; its mirror image
is the other case, so the rule keeps the x -> -x symmetry).  The points stay
ordered (x' <= x <= x'') and depth never decreases.

Tolerances: positions are O(1..10) in float64; the crossing identities hold
to a few ulp of the terms, 1e-12 absolute.
"""
import numpy as np
import pytest

import grainstress
from grainstress.models.characteristics.numpy import _F
from grainstress.backends.numpy.rng import row_uniforms
from grainstress.models.characteristics.plan import STREAM_SPEED

from tests.helpers.characteristics import cscene, generations, positions

F = _F["float64"]
W = 48


def network(delta, height=40, restart=None, c0=1.0):
    s = cscene(delta, c0, restart, silo={"width": W, "height": height}, ensemble={"realisations": 8})
    return s, list(generations(s))


@pytest.mark.parametrize("delta", [0.3, 0.7, 0.95])
def test_children_sit_at_crossings_or_on_the_later_parent(delta):
    s, gens = network(delta, c0=0.8)
    tau0 = 0.5 / 0.8
    arches = 0
    for n, par, c, ch, arch, _ in gens:
        x1, t1 = positions(par, n), n * tau0 + par.eta
        x2 = np.concatenate([x1[:, 1:], x1[:, :1] + W], axis=1)            # right parent i+1 (wrapped)
        t2, c1 = np.roll(t1, -1, axis=1), c
        c2 = np.roll(c, -1, axis=1)
        x, t = positions(ch.born, n + 1), (n + 1) * tau0 + ch.born.eta
        later_is_right = t2 >= t1
        ok = ~arch
        # (a) on both characteristics, and not before either parent
        np.testing.assert_allclose((x - x1)[ok], (c1 * (t - t1))[ok], rtol=0, atol=1e-12)
        np.testing.assert_allclose((x2 - x)[ok], (c2 * (t - t2))[ok], rtol=0, atol=1e-12)
        assert (t[ok] >= np.maximum(t1, t2)[ok] - 1e-12).all()
        # (b) on the later parent (the crossing would have been before it)
        np.testing.assert_allclose(x[arch], np.where(later_is_right, x2, x1)[arch], rtol=0, atol=1e-12)
        np.testing.assert_allclose(t[arch], np.maximum(t1, t2)[arch], rtol=0, atol=1e-12)
        s_cross = ((x2 - x1) + c2 * (t2 - t1)) / (c1 + c2)
        assert (s_cross[arch] < np.maximum(t2 - t1, 0.0)[arch] + 1e-12).all()
        # order preserved, wrap included (to rounding: two children on one parent); depth never decreases
        assert (np.diff(x, axis=1) >= -1e-12).all() and (x[:, -1] <= x[:, 0] + W + 1e-12).all()
        assert (t >= np.maximum(t1, t2) - 1e-12).all()
        arches += int(arch.sum())
    assert arches > 0


def test_arching_counted_at_large_disorder_and_absent_without():
    """The ``arch_total`` observable: > 0 for Δ = 0.6, 0 for Δ = 0, and rare for weak disorder early on."""
    def total(delta):
        s = cscene(delta, silo={"width": W, "height": 60}, ensemble={"realisations": 32})
        return grainstress.run(s).dataset.arch_total.values
    strong, none, weak = total(0.6), total(0.0), total(0.1)
    assert strong[0] == 0 and strong.sum() > 0.2 * W * 32 * 59       # measured: ~40% of the points arch
    assert none.sum() == 0
    assert weak[:10].sum() == 0 and weak.sum() < strong.sum() / 20            # measured 1.5%


def test_arching_rule_keeps_mirror_symmetry():
    """Mirroring x -> -x swaps the parents: the child is the mirror image, arch flag included."""
    rng = np.random.default_rng(2)
    n = 100_000
    xl, xr = rng.uniform(-0.8, 0.8, n), rng.uniform(-0.8, 0.8, n)
    el, er = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    cl, cr = F.speed(rng.uniform(size=n), 1.0, 0.9), F.speed(rng.uniform(size=n), 1.0, 0.9)
    s = F.crossing(xl, xr, el, er, cl, cr)
    a = F.arches(s, el, er)
    sm = F.crossing(-xr, -xl, er, el, cr, cl)
    am = F.arches(sm, er, el)
    agree = a == am
    assert agree.mean() > 0.9999 and a.mean() > 0.1                    # ties differ only by rounding
    xi, xim = F.child_xi(xl, xr, el, er, cl, s, a), F.child_xi(-xr, -xl, er, el, cr, sm, am)
    np.testing.assert_allclose(xim[agree], -xi[agree], rtol=0, atol=1e-12)
    eta, etam = F.child_eta(el, er, s, 0.5, a), F.child_eta(er, el, sm, 0.5, am)
    np.testing.assert_allclose(etam[agree], eta[agree], rtol=0, atol=1e-12)


def test_speeds_follow_the_documented_philox_stream():
    """c of point i in generation n is c0·tan(π/4 + Δ(π/4)(2u - 1)), u = u(seed, r, n, i, draw 0, stream 4)."""
    s = cscene(0.4, 1.7, silo={"width": 13, "height": 5}, ensemble={"realisations": 3, "seed": 11})
    gens = list(generations(s))
    for n, par, c, *_ in gens:
        u = row_uniforms(11, np.arange(3), n, 13, 0, STREAM_SPEED, "float64")
        theta = 0.4 * np.pi / 4 * (2 * u - 1)
        np.testing.assert_allclose(c, 1.7 * np.tan(np.pi / 4 + theta), rtol=1e-15)
        assert (np.abs(theta) <= 0.4 * np.pi / 4).all()
