"""Both force components are conserved on every generation of the network (eqs. ``equiF1``/``equiF2``).

A point emits F = T_R·(c, 1) + T_L·(-c, 1) with the left-going leg taking
the remainder (T_L = F_t - T_R, X_L = F_x - X_R), and every leg reaches
exactly one child, so with periodic sides ΣF_x is the same on every
generation and ΣF_t grows by W·w_g (the response channel: by 0).  The
restart's cloud-in-cell deposit sends f·F and F - f·F of every point to two
sites, so it conserves both components too.

Tolerances.  A child adds 2 legs to its body (2 roundings) and a parent's
remainder costs 1, each at most ½ε of the magnitudes involved, and the legs
are as large as |F_t| + |F_x|/c: |gap| <= 4ε·N per generation with
N = Σ(|F_t| + |F_x|/c) of the parents + Σ(|F_t| + |F_x|) of the children
(the float64 row sums of <= 40 terms add < ε·N).  A deposit costs 2
roundings per part: |gap| <= 4ε·Σ(|F| before + |F| after).  Measured worst
(Δ up to 0.9, 120 generations, forces up to 1e26): 0.84ε (float64) and
0.17ε (float32) for the step, 0.72ε and 0.14ε for the restart.
"""
import numpy as np
import pytest

from tests.helpers.characteristics import abs_sums, cscene, generations, sums

W = 40


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("delta,c0,restart", [(0.1, 1.0, 5.0), (0.5, 0.7, 2.0), (0.9, 1.3, 3.0), (0.3, 0.7, None)],
                         ids=["D0.1-tD5", "D0.5-tD2", "D0.9-tD3", "D0.3-no-restart"])
def test_both_components_conserved_on_every_generation(delta, c0, restart, precision):
    s = cscene(delta, c0, restart, silo={"width": W, "height": 90},
               load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}, ensemble={"realisations": 6},
               observe={"response": {"source": 3}}, run={"backend": "numpy", "precision": precision})
    eps = float(np.finfo(precision).eps)
    restarts = 0
    for n, par, c, ch, arch, restarted in generations(s):
        cc = np.broadcast_to(c, par.xi.shape).astype(np.float64)
        for pf, born, after, body in ((par.f, ch.born.f, ch.f, 1.0), (par.g, ch.born.g, ch.g, 0.0)):
            norm = abs_sums(pf[1]) + (np.abs(np.asarray(pf[0], np.float64)) / cc).sum(axis=1) + abs_sums(*born)
            assert (np.abs(sums(born[1]) - sums(pf[1]) - W * body) <= 4 * eps * norm).all(), n
            assert (np.abs(sums(born[0]) - sums(pf[0])) <= 4 * eps * norm).all(), n
            if restarted:
                norm = abs_sums(*born) + abs_sums(*after)
                assert (np.abs(sums(after[1]) - sums(born[1])) <= 4 * eps * norm).all(), n
                assert (np.abs(sums(after[0]) - sums(born[0])) <= 4 * eps * norm).all(), n
        restarts += restarted
    assert restarts == (0 if restart is None else 89 // int(np.floor(2 * c0 * restart + 0.5)))


def test_each_parent_emits_what_it_holds():
    """T_R + T_L = F_t and X_R + X_L = F_x to one rounding, and X_R = c·T_R: the legs are along (±c, 1)."""
    from grainstress.models.characteristics.numpy import _F
    F = _F["float64"]
    rng = np.random.default_rng(5)
    ft, fx = rng.normal(3.0, 2.0, 10_000), rng.normal(0.0, 2.0, 10_000)
    c = F.speed(rng.uniform(size=10_000), 1.0, 0.8)
    tr = F.emit_t_right(ft, fx, c)
    xr = F.emit_x_right(c, tr)
    tl, xl = F.emit_rest(ft, tr), F.emit_rest(fx, xr)
    eps = np.finfo(float).eps
    assert (np.abs(tr + tl - ft) <= eps * (np.abs(tr) + np.abs(tl))).all()
    assert (np.abs(xr + xl - fx) <= eps * (np.abs(xr) + np.abs(xl))).all()
    np.testing.assert_allclose(xr, c * tr, rtol=0, atol=0)
    # X_L = -c·T_L up to the roundings of the two remainders and of the products
    assert (np.abs(-xl - c * tl) <= 4 * eps * (np.abs(fx) + np.abs(xr) + c * (np.abs(ft) + np.abs(tr)))).all()
