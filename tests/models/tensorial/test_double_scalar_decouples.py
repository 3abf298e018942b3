"""The double-scalar model decouples into two scalar models (eqs. ``msc1``, ``msc2``).

With μ = μ' = c0·v1, η' = 1 + v2, η = c0²(1 + v2) and d_t = d_x = d, the
emission rule sends σ± = c0F_t ± F_x to the children with the scalar weights
q(±1) = ½(d ± (τ/a)λ±), q(0) = 1 - d, where λ+ = c0(1 + v1 + v2) and
λ- = -c0(1 + v2 - v1) are the local characteristic speeds: each σ is a
three-leg scalar model fed c0·w_g per grain.  Tested by running those two
scalar recursions here, independently of the kernel, on the kernel's own
noise (its v1, v2 per grain), and comparing with c0F_t ± F_x of the tensor
run: equal to float64 rounding (1e-12 relative, 60 rows).

When (τ/a)|λ±| ≤ d every q ≥ 0, so σ± ≥ 0 and σzz = (σ+ + σ-)/(2c0) ≥ 0: "by
construction, this special form of disorder does not lead to negative
vertical stresses" (end of section 4), whereas the three-leg model with
p uniform in [0, 1] has a few per cent of negative σzz ("the local forces are
not everywhere positive", section ``numerics``; measured 1.3 % at depth 20 and
3.1 % at depth 80, width 64).
"""
import numpy as np

import grainstress

from tests.helpers.tensorial import rows, tscene

C0 = 0.5
MODEL = {"kind": "double_scalar", "c0": C0, "sigma1": 0.25, "sigma2": 0.3, "tan_psi": 1.0}
LOAD = {"grain_weight": 1.0, "overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}


def scalar_step(s, lam, r, d, body):
    """One row of a three-leg scalar model with per-parent weights ½(d ± rλ), 1 - d (periodic)."""
    tp, tm, t0 = 0.5 * (d + r * lam) * s, 0.5 * (d - r * lam) * s, (1.0 - d) * s
    return body + np.roll(tp, 1, axis=1) + t0 + np.roll(tm, -1, axis=1)


def test_sigma_plus_minus_evolve_as_two_independent_scalar_runs():
    s = tscene(MODEL, silo={"width": 32, "height": 61}, load=LOAD, ensemble={"realisations": 4})
    sp = sm = None
    for t, f, c, new, lost in rows(s):
        if sp is None:
            sp, sm = C0 * f[0] + f[1], C0 * f[0] - f[1]
        v1 = c.mu / C0
        v2 = c.etap - 1.0
        np.testing.assert_allclose(c.mup, c.mu, rtol=0, atol=0)                  # μ' = μ: one noise v1
        np.testing.assert_allclose(c.eta, C0 * C0 * c.etap, rtol=1e-15)           # η = c0² η': one noise v2
        sp = scalar_step(sp, C0 * (1.0 + v1 + v2), 1.0, 1.0, C0 * 1.0)
        sm = scalar_step(sm, -C0 * (1.0 + v2 - v1), 1.0, 1.0, C0 * 1.0)
        scale = np.abs(sp).max() + np.abs(sm).max()
        np.testing.assert_allclose(C0 * new[0] + new[1], sp, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(C0 * new[0] - new[1], sm, rtol=0, atol=1e-12 * scale)
        assert (sp > 0).all() and (sm > 0).all()


def test_double_scalar_has_no_negative_vertical_stress_three_leg_has():
    obs = {"depths": [20, 80], "histogram": {"bins": 40, "u_max": 4.0}}
    common = dict(silo={"width": 64, "height": 80}, load={"grain_weight": 1.0}, observe=obs,
                  ensemble={"realisations": 64, "seed": 3})
    ds = grainstress.run(tscene(MODEL, **common)).dataset
    assert (ds.hist_under.values == 0).all() and (ds.hist_negative_fraction.values == 0).all()
    three = tscene({"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}}, **common)
    neg = grainstress.run(three).dataset.hist_negative_fraction.values
    assert (neg > 0.005).all(), neg
