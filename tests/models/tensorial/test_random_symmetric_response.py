"""The averaged response of the random symmetric model (eqs. ``CRR``, ``RW``; figures ``Gwdfig``, ``green``).

On the lattice the coefficients of row t are drawn independently of the
forces they act on when the noise is redrawn every row (ℓ_t = 1): the
averaged emission is then exactly the emission of the mean coefficients
(Itô, as eq. ``Q2`` for the scalar model), so the *averaged* response is the
bare one, R0 of η = c0², with the peaks at ±c0·t.  This is the paper's
remark after eq. ``coeff2``: "in the limit ℓ_t → 0, the effect of the
randomness completely disappears".  Single realisations still go negative
(the thin line of figure ``green``).

With a correlation time ℓ_t = 16 rows (and ℓ_x = 1, g̃_x = 1 as in the
paper) a weak disorder renormalises the cone, c_R < c0 (eq. ``coeff1``), and
the averaged response goes negative (figure ``Gwdfig``: "the response
function becomes negative in certain intervals").  Measured (σ = 0.3
uniform, c0 = 0.6, tan ψ = 1, depth 41, 4000 realisations):
c_R = 0.5937 ± 0.0003 and R(x = 0, t = 40) = -7.0e-4 at -9.6 standard errors;
widths of the averaged peaks 5.13 ± 0.02 against the bare 5.06 = √(0.64·40).
(σ = 0.5: c_R = 0.5815 ± 0.0005, R(0, 40) = -1.7e-3 at -13 standard errors.)
With ℓ_t = 1 and σ = 0.5: c_R = 0.6004 ± 0.0005 and widths 5.04 ± 0.03.

Tolerances are statistical: pulls (mean - expected)/sem over the sites the
response reaches; with ~40 sites, max |pull| < 4.5 fails by chance with
p < 1e-3.  The signs are asserted at > 5 standard errors.
"""
import numpy as np

import grainstress

from tests.helpers.tensorial import tscene

W, H, SRC = 128, 41, 64
BASE = {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.5, "distribution": "uniform", "tan_psi": 1.0}


def run(model, realisations, seed=7):
    s = tscene(model, silo={"width": W, "height": H}, load={"grain_weight": 1.0},
               observe={"response": {"depths": [H], "source": SRC, "samples": 8}, "profile": False},
               ensemble={"realisations": realisations, "seed": seed})
    return grainstress.run(s).dataset


def test_white_noise_in_depth_leaves_the_averaged_response_bare():
    ds = run(BASE, 1000)
    bare = run({"kind": "de_gennes", "eta": 0.36, "tan_psi": 1.0}, 1).response_mean.sel(response_depth=H).values
    mean = ds.response_mean.sel(response_depth=H).values
    sem = ds.response_sem.sel(response_depth=H).values
    on = bare > 1e-3
    pulls = (mean[on] - bare[on]) / sem[on]
    assert np.abs(pulls).max() < 4.5, pulls
    assert (pulls ** 2).mean() < 1.6
    assert abs(mean.sum() - 1.0) < 1e-12
    # the peaks sit at ±c0 t within their error bars (c0 is not renormalised)
    c, e = float(ds.cone_speed.sel(depth=H)), float(ds.cone_speed_sem.sel(depth=H))
    assert abs(c - 0.6) < 4.5 * e, (c, e)
    # ... while single realisations take negative values (figure green, thin line)
    assert ds.response_samples.values.min() < -1e-3


def test_correlated_noise_pulls_the_peaks_inside_the_cone_and_makes_the_response_negative():
    ds = run({**BASE, "sigma": 0.3, "corr_rows": 16}, 4000)
    c, e = float(ds.cone_speed.sel(depth=H)), float(ds.cone_speed_sem.sel(depth=H))
    assert c < 0.6 - 5 * e, (c, e)                     # c_R < c0: the peaks sit inside ±c0 t
    R = ds.response_mean.sel(response_depth=H).values
    sem = ds.response_sem.sel(response_depth=H).values
    pull = R / np.where(sem > 0, sem, np.inf)
    assert pull.min() < -5, (R.min(), pull.min())     # the averaged response goes negative somewhere
