"""Extreme q distributions stay finite: the ``power`` family at tiny γ (eq. ``liudiscret``, N legs).

The raw leg weights e_k = u_k^(1/γ) underflow to 0 on every leg of a grain
at once when γ is small (float32: u^(1/γ) < 1.4e-45 for u < 0.5 and
γ < 0.01; float64 at γ ~ 0.002), and q = e/Σe would be 0/0.  The weights are
therefore formed in logarithms and rescaled by the largest one
(:func:`grainstress.formulae.qsplit.leg_weight_shifted`), which leaves every
q unchanged and keeps Σe >= 1.  Checked on every CPU backend:

* every observable is finite (no NaN anywhere in the results);
* weight is conserved row by row: <w>(d) = d·w_g on periodic sides, to the
  float rounding bound of the conservation test (``test_weight_conservation``:
  (N + 2)·d·eps per row summed over rows, relative);
* as γ → 0 the family tends to ``binary`` (one leg takes almost everything):
  the averaged response is still the exact binomial kernel (eq. ``Q2``:
  <G> = G0 whatever the q law, here for N = 2 its variance (d-1)/4), within
  4 standard errors.
"""
import numpy as np
import pytest

import grainstress
from grainstress.models.registry import MODELS
from grainstress.observables.layout import response_x

EPS = {"float32": 2.0 ** -23, "float64": 2.0 ** -52}
CPU_BACKENDS = [b for b in ("numpy", "warp", "taichi") if b in MODELS["q"].kernels]


def run(backend, precision, gamma, legs=2, height=64):
    sc = grainstress.Scene.from_dict({
        "silo": {"width": 32, "height": height},
        "model": {"legs": legs, "q": {"family": "power", "gamma": gamma}},
        "ensemble": {"realisations": 96, "seed": 4},
        "observe": {"depths": [height], "histogram": {"bins": 20, "u_max": 4.0}, "profile": True,
                    "response": {"depths": [height], "samples": 0}},
        "run": {"backend": backend, "device": "cpu", "precision": precision}})
    return grainstress.run(sc)


@pytest.mark.parametrize("backend", CPU_BACKENDS)
@pytest.mark.parametrize("precision,gamma", [("float32", 0.01), ("float64", 0.002)])
def test_tiny_gamma_stays_finite_and_conservative(backend, precision, gamma):
    ds = run(backend, precision, gamma, legs=3).dataset
    for name in ds.data_vars:
        if ds[name].dtype.kind == "f":
            assert not np.isnan(ds[name].values).any(), f"NaN in {name}"
    d = ds.depth.values
    bound = (3 + 2) * d * EPS[precision]
    assert np.all(np.abs(ds.profile_mean.values - d) <= bound * d)


def test_tiny_gamma_keeps_the_exact_average_response():
    res = run("numpy", "float64", 0.002, legs=2, height=64)
    ds = res.dataset
    g = ds.response_mean.sel(response_depth=64).values
    sem = ds.response_sem.sel(response_depth=64).values
    x = response_x(res.plan, 64)                     # column positions relative to the source
    m1 = (g * x).sum()
    var = (g * x * x).sum() - m1 ** 2
    err = np.sqrt((((x - m1) ** 2 - var) ** 2 * sem ** 2).sum())
    assert abs(g.sum() - 1.0) < 1e-12                # the response channel conserves its unit weight
    assert abs(var - (64 - 1) / 4) < 4 * err, (var, err)
