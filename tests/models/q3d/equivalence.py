"""Tolerances of the 2+1-D backend equivalence tests (Warp and Taichi against the NumPy reference).

|other - numpy| <= atol + rtol·|numpy| element-wise, as in 2D (tests/models/q/test_warp_equivalence.py):

* float64, and float32 families without log/exp: every grain's arithmetic is the reference's,
  operation by operation and in the same order (no FMA contraction), so the state is the same
  bits (the response samples are compared bit for bit) and only the order of the float64
  statistics sums differs: rtol = 1e-12 (>= n·eps for the n <= 32·64 terms of a granule sum), with
  absolute floors rtol·S (means, sems), rtol·S² (variances), rtol·S²·n (M2) where a result is a
  cancellation of terms of size S: max <w> for the profile, 1 for u and the response, W/2 for the
  centroid, C(0) for the correlation and √C(0) for <δw>.  Histogram counts are exact.
* float32 with log/exp (uniform N >= 3, power): NumPy's SIMD log/exp and the C library's differ by
  a few ulp, so a q differs by δ <= c·u (u = 2^-24, c <= 8 through the normalisation by Σe);
  weight is conserved leg by leg, so after H rows a weight moves by at most 16(N-1)·H·u relative,
  twice that for quadratic observables: rtol = 32(N-1)·H·u, with the same floors.  A histogram count
  then changes only for a u within that distance of a bin edge: with 16 bins of width 1/4 and
  n = R·W²·depths samples of density <= 1, the expected number is <= 2·rtol·n·4 (~0.6 here); at
  most 8 samples may change bin (Poisson tail < 1e-5).
"""
import math

import numpy as np

from grainstress.testing.equivalence import assert_equivalent
from tests.helpers.equivalence import histogram_counts_match, moment_floors

U32 = 2.0 ** -24
HIST = ("hist_counts", "hist_under", "hist_over", "hist_density", "hist_density_sem", "hist_frac_n",
        "hist_frac_mean", "hist_frac_m2", "hist_frac_var", "hist_frac_sem")


def rtol_f32(legs: int, height: int) -> float:
    return 32 * (legs - 1) * height * U32


def tolerances(ref, width: int, rtol: float) -> dict:
    prof = float(np.nanmax(np.abs(ref["profile_mean"].values))) if "profile_mean" in ref else 1.0
    c0 = float(np.nanmax(np.abs(ref["corr_radial_mean"].values[:, 0]))) if "corr_radial_mean" in ref else 1.0
    scale = {"profile": prof, "hist_u": 1.0, "response_xy": 1.0, "response_radial": 1.0,
             "centroid_xy": width / 2, "centroid_r2": (width / 2) ** 2, "corr_radial": c0, "corr_mean": math.sqrt(c0)}
    atol = {"correlation_radial": rtol * c0, "response_samples": rtol}
    for key, s in scale.items():
        if f"{key}_mean" in ref:
            atol.update(moment_floors(ref, key, rtol, s))
    return atol


def check(ref, out, width: int, rtol: float, moved: int = 0, exact_samples: bool = True):
    """Every variable of ``out`` against the reference ``ref`` (see the module docstring)."""
    if "hist_counts" in ref:
        histogram_counts_match(ref, out, moved)
        keep = [v for v in HIST if v in ref]
        ref, out = ref.drop_vars(keep), out.drop_vars([v for v in keep if v in out])
    if exact_samples and "response_samples" in ref:
        np.testing.assert_array_equal(ref.response_samples.values, out.response_samples.values)
    assert_equivalent(ref, out, rtol=rtol, atol=0.0, atol_by_var=tolerances(ref, width, rtol))
