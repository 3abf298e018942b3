"""The response to a unit point force (figure ``green``: silo of width 100a, Δ = 0.2).

Checked, at depth t = 25.5a (generation 51) with 1024 realisations:

* conservation: Σ_x R(x,t) = 1 in every realisation (to rounding, 1e-12);
* mirror symmetry of the averaged response, R(x) = R(-x) within its error
  bars (χ²/dof of the antisymmetric part below 2; measured 0.5);
* the unaveraged response "takes negative values" (thin line of the figure):
  every sample has a site below -0.1 (measured -0.3 to -0.4);
* the peaks stay on x = ±c0·t at this depth and the averaged response is
  negative on the inner side of each peak and has its longer tail on the
  outer side: "the structure of the peaks we obtain numerically is reversed
  compared to that of our analytical calculation" (for g̃_x(Λ) < 0 "the small
  dips are located inside the peaks and the longer tail extends outwards.
  This is actually what we obtain numerically").  Measured (2000
  realisations): R(c0t - 1) = -0.109 ± 0.008, R(c0t + 1) = +0.092 ± 0.006;
  asserted beyond 5 standard errors.
"""
import numpy as np

import grainstress
from grainstress.observables.layout import response_x

from tests.helpers.characteristics import cscene

W, SRC, D = 100, 50, 52      # generation 51: odd, so the column centres x = ±0.5, ±1.5 ... mirror


def test_green_function_at_delta_0_2():
    s = cscene(0.2, 1.0, None, silo={"width": W, "height": D}, ensemble={"realisations": 1024},
               observe={"response": {"depths": [D], "source": SRC, "samples": 4}})
    res = grainstress.run(s)
    ds = res.dataset
    x = response_x(res.plan, D)
    x = np.where(x >= W / 2, x - W, x)
    R = ds.response_mean.sel(response_depth=D).values
    e = ds.response_sem.sel(response_depth=D).values
    samples = ds.response_samples.sel(response_depth=D).values
    np.testing.assert_allclose(samples.sum(axis=1), 1.0, rtol=1e-12)
    assert abs(R.sum() - 1.0) < 1e-12
    # mirror symmetry: x -> -x maps column x to column -x (both are column centres)
    o = np.argsort(x)
    assert np.array_equal(x[o], -x[o][::-1])
    anti = (R[o] - R[o][::-1]) / np.sqrt(e[o] ** 2 + e[o][::-1] ** 2 + 1e-300)
    assert np.mean(anti[e[o] > 0] ** 2) < 2.0
    assert (samples.min(axis=1) < -0.1).all()
    ct = 0.5 * (D - 1)                                   # c0·t in columns, c0 = 1
    for side in (1, -1):
        at = lambda v: int(np.flatnonzero(np.isclose(x, side * v))[0])  # noqa: E731
        peak = R[at(ct)]
        assert peak == max(R[x * side > 0])              # the peak is still on the bare ray
        assert R[at(ct - 1)] < -5 * e[at(ct - 1)]        # dip inside
        assert R[at(ct + 1)] > 5 * e[at(ct + 1)]         # tail outside
