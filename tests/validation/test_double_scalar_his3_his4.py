"""Double-scalar histograms (eqs. ``his1``-``his4``): σzz and σxz fluctuate equally when σ1 = σ2.

Section 5.1 writes c0·σzz = (σ+ + σ-)/2 and σxz = (σ+ - σ-)/2 with σ± two
*independent* scalar fields of the same law; ``his3``/``his4`` are the
resulting P(σzz), P(σxz).  Their checkable consequence on any lattice and at
any depth: var(σxz) = var(c0·σzz), since var((σ+ ± σ-)/2) = (var σ+ +
var σ-)/4 ± cov/2 and the covariance vanishes (``his3`` and ``his4`` both
have variance 1 in their units).  With the observables' normalisation
(u = F_t/<F_t>, v = F_x/<F_t>) the prediction is

    R = var(v) / (c0² var(u)) = 1.

On this lattice σ± are two scalar models with local speeds
λ± = ±c0(1 + v2 ± v1) (``test_double_scalar_decouples``), so they are driven by
the noises v2 + v1 and v2 - v1, whose covariance is σ2² - σ1²: the two fields
are independent only when **σ1 = σ2**.  That is the reading under which
``his1``/``his2`` hold; the paper does not state it.

Measured (8 seeds × 32 realisations, 128 × 256 silo, c0 = 0.5, tan ψ = 1;
error: spread of the 8 seeds / √8):

* σ1 = σ2 = 0.25: R = 1.002 ± 0.010 (depth 32), 1.000 ± 0.013 (depth 256);
* σ1 = 0.25, σ2 = 0: R = 0.358 ± 0.004 and 0.467 ± 0.006 (anti-correlated
  noises v1, -v1: c0σzz fluctuates more than σxz);
* the random symmetric model (``RW``) at c0 = 0.5, σ = 0.25: R = 2.77 ± 0.03
  and 2.16 ± 0.02.

Tolerance: |R - 1| < 4 standard errors of the seed mean; each contrast must
lie more than 10 of its own standard errors away from 1.
"""
import numpy as np
import pytest

import grainstress

C0 = 0.5
DEPTHS = (32, 256)


def ratios(model: dict, seeds: int = 8) -> dict[int, np.ndarray]:
    out = {d: [] for d in DEPTHS}
    for seed in range(seeds):
        sc = grainstress.Scene.from_dict({
            "silo": {"width": 128, "height": max(DEPTHS)}, "model": model, "load": {"grain_weight": 1.0},
            "ensemble": {"realisations": 32, "seed": seed},
            "observe": {"depths": list(DEPTHS), "histogram": {"bins": 40, "u_max": 4.0}, "profile": False},
            "run": {"backend": "auto", "precision": "float64"}})
        ds = grainstress.run(sc).dataset
        for d in DEPTHS:
            x = ds.sel(hist_depth=d)
            out[d].append(float(x.hist_sxz_u_var) / C0 ** 2 / float(x.hist_u_var))
    return {d: np.array(r) for d, r in out.items()}


def mean_sem(r: np.ndarray) -> tuple[float, float]:
    return float(r.mean()), float(r.std(ddof=1) / np.sqrt(len(r)))


@pytest.mark.parametrize("depth", DEPTHS)
def test_his3_his4_sigma_zz_and_sigma_xz_have_equal_variance(depth):
    r = ratios({"kind": "double_scalar", "c0": C0, "sigma1": 0.25, "sigma2": 0.25, "tan_psi": 1.0})[depth]
    m, e = mean_sem(r)
    assert abs(m - 1.0) < 4 * e, f"R = {m:.4f} ± {e:.4f} at depth {depth}"


def test_unequal_noises_correlate_the_characteristic_fields():
    for depth, r in ratios({"kind": "double_scalar", "c0": C0, "sigma1": 0.25, "sigma2": 0.0,
                            "tan_psi": 1.0}).items():
        m, e = mean_sem(r)
        assert 1.0 - m > 10 * e, f"R = {m:.4f} ± {e:.4f} at depth {depth}"


def test_random_symmetric_model_breaks_the_equality():
    for depth, r in ratios({"kind": "random_symmetric", "c0": C0, "sigma": 0.25, "tan_psi": 1.0}).items():
        m, e = mean_sem(r)
        assert m - 1.0 > 10 * e, f"R = {m:.4f} ± {e:.4f} at depth {depth}"
