"""Section 3.4 (figure ``Cvectfig``, eq. ``Cohv``): under a random overload the tensorial
correlation C(x,t) has a second peak at x = 2 c_R t — information travels along the cone —
which the scalar model lacks (its correlation is structureless, figures CFCfig/CSCfig).

Three-leg model, tan ψ = 1, p uniform on [0, 0.2]: the cone speed of the mean coefficients is
c = sqrt(1 - <p>) tan ψ = sqrt(0.9) columns per row.  Tolerance: two columns (the lattice
spacing of the sub-lattice the rays live on) plus the peak's width-limited resolution.
"""
import numpy as np

import grainstress


def test_Cvectfig_second_correlation_peak_at_2_cR_t(full):
    s = grainstress.Scene.from_dict({
        "silo": {"width": 256, "height": 41},
        "model": {"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 0.2}},
        "load": {"grain_weight": 0.0, "overload": {"kind": "random", "A0": 1.0}},
        "ensemble": {"realisations": 4000 if full else 400, "seed": 3},
        "observe": {"depths": [21, 41], "correlation": {"max_lag": 100}, "profile": False},
        "run": {"backend": "auto"}})
    ds = grainstress.run(s).dataset
    c = np.sqrt(0.9)
    for d in (21, 41):
        C = ds.correlation.sel(corr_depth=d).values
        sem = ds.corr_sem.sel(corr_depth=d).values
        lag = ds.lag.values
        far = lag > 10
        peak = lag[far][np.argmax(C[far])]
        assert abs(peak - 2 * c * (d - 1)) <= 2.0, (d, peak)
        i = int(np.flatnonzero(lag == peak)[0])
        assert C[i] > 10 * sem[i]                       # a real peak, not noise
        assert C[i] > 5 * np.abs(C[(lag > 10) & (lag < peak - 10)]).max()   # nothing in between
