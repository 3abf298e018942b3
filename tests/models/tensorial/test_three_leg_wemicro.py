"""The three-leg model written as each parent's emission (design note) is eqs. ``wemicro1``/``wemicro2``.

* Uniform p: one row of the emission form equals the paper's gather form
  F_x(i,j) = ½[F_x(i-1)+F_x(i+1)] + ½(1-p)tanψ[F_t(i-1)-F_t(i+1)],
  F_t(i,j) = w0 + pF_t(i) + ½(1-p)[F_t(i-1)+F_t(i+1)] + [F_x(i-1)-F_x(i+1)]/(2tanψ),
  to float64 rounding: the two forms sum the same terms in different orders,
  so a row differs by a few ulps of the largest term (tolerance 1e-14·max|F|
  per row, 1e-12 relative after 60 rows of accumulation).
* The three-leg model is the de Gennes special case η = (1-p)tan²ψ = c0²,
  η' = 1, μ = μ' = 0, d_t = 1 - p, d_x = 1: both kinds give identical bits.
"""
import numpy as np
import pytest

import grainstress

from tests.helpers.tensorial import rows, tscene

LOAD = {"grain_weight": 1.0, "overload": {"kind": "random", "A0": 2.0, "mean": 1.0}}


def wemicro(ft, fx, p, tan_psi, w0):
    """Eqs. wemicro1/wemicro2 as printed (periodic sides): the children's forces from their three parents."""
    lt, rt = np.roll(ft, 1, axis=1), np.roll(ft, -1, axis=1)      # F(i-1), F(i+1)
    lx, rx = np.roll(fx, 1, axis=1), np.roll(fx, -1, axis=1)
    new_x = 0.5 * (lx + rx) + 0.5 * (1 - p) * tan_psi * (lt - rt)
    new_t = w0 + p * ft + 0.5 * (1 - p) * (lt + rt) + (lx - rx) / (2 * tan_psi)
    return new_t, new_x


@pytest.mark.parametrize("p", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("tan_psi", [0.7, 1.0, 1.6])
def test_emission_form_reproduces_wemicro_for_uniform_p(p, tan_psi):
    s = tscene({"kind": "three_leg", "p": p, "tan_psi": tan_psi}, silo={"width": 24, "height": 61},
               load=LOAD, ensemble={"realisations": 3})
    acc = None
    for t, f, c, new, lost in rows(s):
        ref_t, ref_x = wemicro(f[0], f[1], p, tan_psi, 1.0)
        scale = max(np.abs(f[0]).max(), np.abs(f[1]).max(), 1.0)
        np.testing.assert_allclose(new[0], ref_t, rtol=0, atol=1e-14 * scale)
        np.testing.assert_allclose(new[1], ref_x, rtol=0, atol=1e-14 * scale)
        acc = (ref_t, ref_x) if acc is None else wemicro(acc[0], acc[1], p, tan_psi, 1.0)
    np.testing.assert_allclose(new[0], acc[0], rtol=1e-12, atol=1e-12 * np.abs(acc[0]).max())
    np.testing.assert_allclose(new[1], acc[1], rtol=0, atol=1e-12 * np.abs(acc[0]).max())


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("p,tan_psi", [(0.0, 1.0), (0.35, 0.8), (0.9, 2.5)])
def test_three_leg_is_de_gennes_with_eta_c0sq_etaprime_1(p, tan_psi, precision):
    obs = {"depths": [5, 30], "histogram": {"bins": 16, "u_max": 4.0}, "correlation": {"max_lag": 4},
           "response": {"depths": [10, 30], "samples": 2}, "fields": True}
    common = dict(silo={"width": 32, "height": 30}, load=LOAD, observe=obs, ensemble={"realisations": 40, "seed": 5},
                  run={"backend": "numpy", "precision": precision})
    three = tscene({"kind": "three_leg", "p": p, "tan_psi": tan_psi}, **common)
    eta = (1.0 - p) * (tan_psi * tan_psi)            # the float64 value the three-leg plan derives
    dg = tscene({"kind": "de_gennes", "eta": eta, "eta_prime": 1.0, "mu": 0.0, "mu_prime": 0.0,
                 "spread_t": 1.0 - p, "spread_x": 1.0, "tan_psi": tan_psi}, **common)
    a, b = grainstress.run(three), grainstress.run(dg)
    assert a.plan.coef["eta"].mean == eta and a.plan.spread_t == 1.0 - p
    assert sorted(a.dataset.data_vars) == sorted(b.dataset.data_vars)
    for name in a.dataset.data_vars:
        np.testing.assert_array_equal(a.dataset[name].values, b.dataset[name].values, err_msg=name)
    for r in a.fields:
        np.testing.assert_array_equal(a.fields[r], b.fields[r])
