"""The no-tension rules (``model.no_tension``, issue 17 §4) on the NumPy reference: what they keep exactly.

Rules and reading: :mod:`grainstress.models.tensorial.formulae.emission`.  Checked here:

* conservation: each parent still emits exactly what it holds, so with periodic sides ΣF_x is
  the same on every row and ΣF_t grows by W·w_g, and with open sides the outflow closes both
  balances; float64 tolerance 1e-12 relative to Σ(|F_t| + |F_x|) of the row (as
  ``test_force_conservation``: a few ulps per row total of a few hundred terms);
* no tension by construction: every outer leg's T_t >= 0 exactly (the opened leg is set to 0,
  the surviving one is |first moment| >= 0 or F_t >= 0) and so is the middle leg of a parent the
  rule acted on (F_t - kept with kept <= F_t, the test itself; IEEE subtraction of a <= b gives
  >= 0); a parent it left alone keeps its middle leg F_t - (T(+1) + T(-1)), which is (1 - d_t)·F_t
  >= 0 up to 2 roundings, i.e. >= -2·eps·F_t where d_t = 1 (2 ulps); so every F_t >= w_g (the
  body weight covers those ulps) and ``hist_negative_fraction`` is exactly 0, where the same
  scene without the rule has negatives (so the check can fail);
* per parent: a parent none of whose legs pulls is emitted with the rule-free bits; under
  ``open_legs`` the first moment T_t(+1) - T_t(-1) is kept to rounding (2 roundings of the
  original legs, 4·eps·|T|), and in the three-leg model the surviving legs carry forces parallel
  to themselves, T_x(δ) = δ·tan ψ·T_t(δ) (the unique compressive split, fig. ``threeleg``), to
  the same rounding; a grain resting on one leg (``arch``, or outside the lattice cone) sends its
  (F_t, F_x) whole down that leg, exactly;
* the response channel is the tangent response: (F(load + ε·δ_source) - F(load))/ε equals g
  for ε = 1e-7 up to the rounding of the difference, 1e-6 relative to max|g| (|F| <= 40 here:
  40·2^-52/1e-7 ~ 1e-7 per operation chain), where no decision flips (with ε = 1e-7 a flip
  needs a leg within 1e-7 of zero: measured none in these scenes); Σg_t = 1 and Σg_x = 0 on
  every row (periodic), 1e-12;
* bad input names its key; "off" is the absent key (the same plan: the kernels compile to the
  code they had before the rule existed, which ``tests/golden`` checks bit for bit).
"""
import numpy as np
import pytest

import grainstress
from grainstress.models.registry import plan_from_scene
from grainstress.models.tensorial.numpy import TKernel
from grainstress.scene import SceneError

from tests.helpers.tensorial import abs_sums, sums, tscene

RULES = ("open_legs", "arch")
EPS = float(np.finfo(np.float64).eps)
THREE_LEG = {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}, "tan_psi": 0.8}
# the de Gennes family pulls only when little of F_t spreads (d_t small: |τ/a·flux_t| > d_t·F_t);
# measured on 24 x 60 x 6: 5 % (RW) and 14 % (de Gennes) of the parents have a pulling leg
MODELS = {
    "three-leg-pM1": THREE_LEG,
    "random-symmetric": {"kind": "random_symmetric", "c0": 0.5, "sigma": 0.5, "spread_t": 0.2},
    "de-gennes-side-spread": {"kind": "de_gennes", "spread_t": 0.1, "eta": {"kind": "random", "mean": 0.2, "sigma": 0.5},
                              "mu": {"kind": "side", "value": 0.1},
                              "mu_prime": {"kind": "random", "mean": 0.0, "scale": 0.1, "sigma": 0.5}},
}


def with_rule(model, rule):
    return {**model, "no_tension": rule} if rule else dict(model)


def drive(scene):
    """Yield (t, parents' state, coefficients, children's state, lost, rule, rule-free children) row by row."""
    k = TKernel(plan_from_scene(scene))
    rs = np.arange(scene.ensemble.realisations)
    f, _ = k.top(rs)
    for t in range(k.plan.height - 1):
        c = k.coefficients(rs, t)
        new, lost, rule = k.emit_rule(f, c, k.body(t + 1))
        yield t, f, c, new, lost, rule, k
        f = new


def legs_of(k, f, c, rule):
    """(T_t(+1), T_t(-1), T_x(+1), T_x(-1)) of every parent after the rule (the reference's own arithmetic)."""
    F, r = k.F, k.r
    rft = F.scaled_flux(r, c.etap, f[1]) if c.mup is None else F.scaled_flux2(r, c.etap, f[1], c.mup, f[0])
    rfx = F.scaled_flux(r, c.eta, f[0]) if c.mu is None else F.scaled_flux2(r, c.eta, f[0], c.mu, f[1])
    raw = [(F.emit_plus(d, v, rf), F.emit_minus(d, v, rf)) for v, d, rf in ((f[0], c.dt, rft), (f[1], c.dx, rfx))]
    _, new = k._no_tension(f, raw, rule)
    return raw, new


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("boundary", ["periodic", "open"])
@pytest.mark.parametrize("model", list(MODELS.values()), ids=list(MODELS))
def test_both_components_conserved_and_no_leg_pulls(model, boundary, rule):
    s = tscene(with_rule(model, rule), silo={"width": 24, "height": 60, "boundary": boundary},
               load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}, ensemble={"realisations": 6})
    W, wg = s.silo.width, s.load.grain_weight
    opened = 0
    for t, f, c, new, lost, (side, full), k in drive(s):
        out_t = 0.0 if lost is None else lost[0].sum(axis=1)
        out_x = 0.0 if lost is None else lost[1].sum(axis=1)
        norm = abs_sums(*new)
        assert (np.abs(sums(new[0]) - (sums(f[0]) + W * wg - out_t)) <= 1e-12 * norm).all()
        assert (np.abs(sums(new[1]) - (sums(f[1]) - out_x)) <= 1e-12 * norm).all()
        _, ((tp, tm), _) = legs_of(k, f, c, (side, full))
        t0 = f[0] - (tp + tm)
        assert (tp >= 0).all() and (tm >= 0).all()
        assert (t0[side != 0] >= 0).all()                       # F_t - kept with kept <= F_t
        assert (t0 >= -2 * EPS * f[0]).all()                    # d_t = 1, no leg pulls: 0 up to rounding
        assert new[0].min() >= wg
        opened += int((side != 0).sum())
    assert opened > 100          # the rule acted (the check above could fail)


@pytest.mark.parametrize("rule", RULES)
def test_negative_fraction_is_zero_with_the_rule_and_not_without(rule):
    obs = {"depths": [20, 40], "histogram": {"bins": 20, "u_max": 4.0}, "profile": True}
    base = tscene(THREE_LEG, silo={"width": 32, "height": 40}, ensemble={"realisations": 32}, observe=obs)
    without = grainstress.run(base).dataset
    assert (without.hist_negative_fraction.values > 0.01).all()         # measured 0.03-0.05
    ds = grainstress.run(base.replace(**{"model.no_tension": rule})).dataset
    assert (ds.hist_negative_fraction.values == 0.0).all()
    assert (ds.hist_under.values == 0).all()
    # F_t is conserved whatever the rule: the mean profile is d·w_g exactly as without it
    np.testing.assert_allclose(ds.profile_mean.values, without.profile_mean.values, rtol=1e-12)


@pytest.mark.parametrize("rule", RULES)
def test_per_parent_identities(rule):
    s = tscene(with_rule(THREE_LEG, rule), silo={"width": 24, "height": 40}, ensemble={"realisations": 8})
    tan_psi, eps = 0.8, EPS
    seen = {"none": 0, "two": 0, "one": 0}
    for t, f, c, new, lost, (side, full), k in drive(s):
        ((tp0, tm0), (xp0, xm0)), ((tp, tm), (xp, xm)) = legs_of(k, f, c, (side, full))
        none = side == 0
        # a parent none of whose legs pulls: the rule-free legs, bit for bit
        for a, b in ((tp, tp0), (tm, tm0), (xp, xp0), (xm, xm0)):
            assert (a[none] == b[none]).all()
        # resting on one leg: that leg carries (F_t, F_x) whole, the other two nothing
        one = full & ~none
        keep_t = np.where(side < 0, tp, tm)
        keep_x = np.where(side < 0, xp, xm)
        gone_t = np.where(side < 0, tm, tp)
        assert (keep_t[one] == f[0][one]).all() and (keep_x[one] == f[1][one]).all()
        assert (gone_t[~none] == 0).all() and (f[0][one] - keep_t[one] == 0).all()
        two = ~full & ~none
        if rule == "open_legs":
            scale = 4 * eps * (np.abs(tp0) + np.abs(tm0) + np.abs(xp0) + np.abs(xm0))
            # the first moment of F_t is kept
            assert (np.abs((tp - tm) - (tp0 - tm0))[two] <= scale[two]).all()
            # the surviving outer leg carries a force parallel to itself: T_x(δ) = δ tan ψ T_t(δ)
            assert (np.abs(xp - tan_psi * tp)[two & (side < 0)] <= tan_psi * scale[two & (side < 0)]).all()
            assert (np.abs(xm + tan_psi * tm)[two & (side > 0)] <= tan_psi * scale[two & (side > 0)]).all()
        else:
            assert not two.any()                  # arch: every opening rests the grain on one leg
            # the three-leg legs all carry forces inside the lattice cone, which is convex: a child's
            # (F_x, F_t) (legs + body (0, w_g)) stays inside it, so no grain ever rests on one leg
            assert (np.abs(new[1]) <= tan_psi * new[0] * (1 + 8 * eps)).all()
        seen["none"] += int(none.sum())
        seen["two"] += int(two.sum())
        seen["one"] += int(one.sum())
    if rule == "open_legs":
        assert seen["one"] == 0 and seen["two"] > 500 and seen["none"] > 1000
    else:
        assert seen["two"] == 0 and seen["one"] > 500 and seen["none"] > 1000


@pytest.mark.parametrize("rule", RULES)
def test_every_case_of_the_rule_on_crafted_parents(rule):
    """Parents (F_t, F_x) = (1, a) of the three-leg model, p = 1/2, tan ψ = 1: T_t(±1) = (1/2 ± a)/2 pulls
    for |a| > 1/2, and |a| > 1 lies outside the lattice cone.  Every value below is exact in binary."""
    s = tscene({"kind": "three_leg", "p": 0.5, "no_tension": rule}, silo={"width": 7, "height": 2},
               ensemble={"realisations": 1})
    k = TKernel(plan_from_scene(s))
    a = np.array([[-2.0, -0.75, -0.25, 0.0, 0.25, 0.75, 2.0]])
    f = (np.ones_like(a), a)
    c = k.coefficients(np.arange(1), 0)
    raw, ((tp, tm), (xp, xm)) = legs_of(k, f, c, None)
    (tp0, tm0), (xp0, xm0) = raw
    free = np.abs(a[0]) < 0.5
    for x, y in ((tp, tp0), (tm, tm0), (xp, xp0), (xm, xm0)):
        assert (x[0, free] == y[0, free]).all()
    # a = 0.75: the left leg pulls (T_t(-1) = -1/8)
    j = 5
    if rule == "open_legs":   # the right leg takes the first moment 3/4, and F_x whole: parallel to itself
        assert (tp[0, j], tm[0, j], xp[0, j], xm[0, j]) == (0.75, 0.0, 0.75, 0.0)
    else:                     # arch: the grain rests on the right leg alone
        assert (tp[0, j], tm[0, j], xp[0, j], xm[0, j]) == (1.0, 0.0, 0.75, 0.0)
    assert (tp[0, 1], tm[0, 1], xp[0, 1], xm[0, 1]) == (0.0, tp[0, j], 0.0, -xp[0, j])    # the mirror image
    # a = 2: outside the cone, both rules rest the grain on the right leg, (F_t, F_x) whole
    assert (tp[0, 6], tm[0, 6], xp[0, 6], xm[0, 6]) == (1.0, 0.0, 2.0, 0.0)
    assert (tp[0, 0], tm[0, 0], xp[0, 0], xm[0, 0]) == (0.0, 1.0, 0.0, -2.0)
    # one row down: every column still received exactly what the parents held
    new, _ = k.emit(f, c, 0.0)
    assert new[0].sum() == 7.0 and new[1].sum() == a.sum()


@pytest.mark.parametrize("rule", RULES)
def test_response_channel_is_the_tangent_response(rule):
    W, H, R, eps = 20, 30, 6, 1e-7
    s = tscene(with_rule(THREE_LEG, rule), silo={"width": W, "height": H}, ensemble={"realisations": R},
               observe={"depths": [H], "response": {"depths": [H], "samples": 1}})
    k = TKernel(plan_from_scene(s))
    rs = np.arange(R)
    f, g = k.top(rs)
    fe = (f[0] + eps * g[0], f[1])
    flips = 0
    for t in range(H - 1):
        c = k.coefficients(rs, t)
        body = k.body(t + 1)
        f, _, rule_f = k.emit_rule(f, c, body)
        g, _ = k.emit(g, c, 0.0, rule_f)
        fe, _, rule_e = k.emit_rule(fe, c, body)
        flips += int((rule_f[0] != rule_e[0]).sum() + (rule_f[1] != rule_e[1]).sum())
        np.testing.assert_allclose(sums(g[0]), 1.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sums(g[1]), 0.0, rtol=0, atol=1e-12)
    assert flips == 0
    scale = float(np.abs(g[0]).max())
    assert scale > 0.05                  # a response that went somewhere
    for a, b, tangent in zip(fe, f, g):
        assert np.abs((a - b) / eps - tangent).max() <= 1e-6 * max(scale, 1.0)


def test_bad_input_is_named_by_key():
    with pytest.raises(SceneError, match=r"model\.no_tension"):
        tscene({**THREE_LEG, "no_tension": "sideways"})
    with pytest.raises(SceneError, match=r"load\.overload\.B0: must keep the top row's F_t .* >= 0"):
        tscene({**THREE_LEG, "no_tension": "arch"}, load={"overload": {"kind": "uniform", "B0": -2.0}})
    with pytest.raises(SceneError, match=r"load\.overload\.mean: .*mean - sqrt\(3\)·A0"):
        tscene({"kind": "random_symmetric", "c0": 0.5, "sigma": 0.2, "no_tension": "open_legs"},
               load={"overload": {"kind": "random", "A0": 1.0, "mean": 0.5}})
    # without a rule the same loads are accepted (negative loads are the linear model's business)
    tscene(THREE_LEG, load={"overload": {"kind": "uniform", "B0": -2.0}})


def test_off_is_the_absent_key_and_leaves_the_plan_unchanged():
    plain = tscene(THREE_LEG)
    off = tscene({**THREE_LEG, "no_tension": "off"})
    assert plan_from_scene(plain) == plan_from_scene(off)
    assert plan_from_scene(plain).no_tension == ""
    assert "no_tension" not in plain.to_dict()["model"]          # the resolved scene is what it was
    on = plan_from_scene(tscene({**THREE_LEG, "no_tension": "open_legs"}))
    assert on.no_tension == "open_legs" and any("no tension (open_legs)" in e for e in on.effects())
