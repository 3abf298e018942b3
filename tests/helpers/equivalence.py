"""Helpers shared by the backend equivalence tests (Taichi and Warp against the NumPy reference).

Imported as ``from tests.helpers.equivalence import ...`` by the equivalence tests of every model.
Nothing here states a tolerance: each test module's docstring says where its bounds
come from and passes them in.

* :func:`histogram_counts_match`: the histogram counts of two datasets, with under- and
  overflow, agree exactly or within ``moved`` values changing bin;
* :func:`same_bits`: two ``BatchResult`` hold the same bits in every granule summary and sample;
* :func:`moment_floors`, :func:`check_within`: the absolute floors of a moment family and the
  check of every variable of a dataset (the bounds c and scales s come from the caller);
* :func:`run_cuda_child`, :func:`enter_taichi_cuda_case`: run the CUDA cases of a test module in a
  child pytest process (a Taichi process holds one architecture; the CPU tests of the session
  initialise it first);
* :func:`feature_scene`, :func:`check_pressure_floors`, :func:`pile_weight_profile` and the
  case tables: the section 2.5 effect scenes of ``test_*_features_equivalence.py``.
"""
import os
import subprocess
import sys

import numpy as np

import grainstress
from grainstress.testing.equivalence import assert_equivalent

# -- histograms and bits ------------------------------------------------------------------------


def hist_table(ds):
    """(depth, under + bins + over) histogram counts of a dataset."""
    return np.concatenate([ds["hist_under"].values[:, None], ds["hist_counts"].values,
                           ds["hist_over"].values[:, None]], axis=1)


def histogram_counts_match(ref, out, moved=0):
    """The same number of values per depth, and at most ``moved`` of them in another bin."""
    a, b = hist_table(ref), hist_table(out)
    assert (a.sum(axis=1) == b.sum(axis=1)).all()
    assert np.abs(a - b).sum() <= 2 * moved, f"histogram counts differ by {np.abs(a - b).sum()}"


def same_bits(a, b):
    """Two BatchResults hold the same bits in every granule summary and sample."""
    assert len(a.granules) == len(b.granules)
    for ga, gb in zip(a.granules, b.granules):
        assert ga.keys() == gb.keys()
        for k in ga:
            x, y = ga[k], gb[k]
            if isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y, err_msg=k)
            else:
                for f in ("n", "mean", "m2"):
                    np.testing.assert_array_equal(getattr(x, f), getattr(y, f), err_msg=f"{k}.{f}")
    for r in a.samples:
        np.testing.assert_array_equal(a.samples[r], b.samples[r])


# -- tolerance tables -----------------------------------------------------------------------------

EXACT_ROWS = ("response_samples", "field_w", "field_g")


def moment_floors(ref, key: str, c: float, s: float) -> dict:
    """Absolute floors of the moments of observable ``key`` for a relative bound c and summands of size s:
    c·s (mean, sem), c·s² (var), c·n·s² (M2, n the largest count), and exact counts."""
    n = float(np.max(ref[f"{key}_n"].values))
    return {f"{key}_mean": c * s, f"{key}_sem": c * s, f"{key}_var": c * s * s,
            f"{key}_m2": c * n * s * s, f"{key}_n": 0.0}


def check_within(ref, out, c, tolerances, hist_vars, moved=0, exact_rows=True):
    """Histogram counts exact (or within ``moved`` values changing bin), the kept rows (response samples,
    full fields) bit for bit if ``exact_rows``, then every other variable within rtol = c and the
    absolute floors ``tolerances(ref)`` (computed without the histogram variables ``hist_vars``)."""
    if "hist_counts" in ref:
        histogram_counts_match(ref, out, moved)
        ref, out = ref.drop_vars([v for v in hist_vars if v in ref]), out.drop_vars([v for v in hist_vars if v in out])
    if exact_rows:
        for v in EXACT_ROWS:
            if v in ref:
                np.testing.assert_array_equal(ref[v].values, out[v].values, err_msg=v)
    assert_equivalent(ref, out, rtol=c, atol=0.0, atol_by_var=tolerances(ref))


# -- CUDA in a child process --------------------------------------------------------------------


def run_cuda_child(test_file: str, child_var: str, select: str):
    """Run the tests of ``test_file`` matching ``-k select`` in a child pytest with ``child_var`` set.

    Skips when called in the child itself; fails with the child's output tail if any case fails.
    """
    import pytest

    if os.environ.get(child_var):
        pytest.skip("this is the child")
    env = {**os.environ, child_var: "1"}
    proc = subprocess.run([sys.executable, "-m", "pytest", test_file, "-q", "-p", "no:cacheprovider",
                           "-k", select], env=env, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


def enter_taichi_cuda_case(child_var: str, monkeypatch=None, kernel=None, design: str | None = None):
    """Start a Taichi CUDA case: skipped outside the child process of :func:`run_cuda_child`; there the
    runtime is on CUDA and, when given, ``kernel`` (QKernel or TKernel) runs ``design`` for every batch."""
    import pytest

    if not os.environ.get(child_var):
        pytest.skip("runs in the child process")
    from grainstress.backends.taichi import runtime

    assert runtime.ensure("cuda") == "cuda"
    if kernel is not None:
        monkeypatch.setattr(kernel, "design_for", lambda self, nb: design)


# -- section 2.5 effect scenes ------------------------------------------------------------------

FEATURE_R, FEATURE_BATCH = 70, 32       # 70 realisations in batches of 32: a short last batch and granule


def feature_scene(width, height, legs=2, q=None, boundary="periodic", precision="float64", pile=None, bias=None,
                  pressure=False, response=True, hist=True, fields=False, overload=None, seed=29):
    """A small NumPy scene with the section 2.5 effects asked for (walls, pile, bias, pressure)."""
    depths = [1, height // 2, height]
    observe = {"depths": depths, "profile": True, "outflow": boundary == "absorbing", "pressure": pressure,
               "fields": fields}
    if hist:
        observe["histogram"] = {"bins": 12, "u_max": 4.0}
    if response:
        observe["response"] = {"depths": depths, "samples": 3}
    model = {"legs": legs, "q": q or {"family": "uniform"}}
    if bias:
        model.update(bias=bias, q={"family": "fixed"})
    d = {"silo": {"width": width, "height": height, "boundary": boundary}, "model": model,
         "load": {"overload": overload or {"kind": "none"}},
         "ensemble": {"realisations": FEATURE_R, "seed": seed, "batch": FEATURE_BATCH}, "observe": observe,
         "run": {"backend": "numpy", "precision": precision}}
    if pile:
        d["pile"] = pile
    return grainstress.Scene.from_dict(d)


def check_pressure_floors(ref, out, rtol, S):
    """The pressure profile (if observed) within rtol with the floors of the weight of scale ``S``
    (:func:`moment_floors`: rtol·S, rtol·S², rtol·S²·n).  Returns both datasets without it."""
    pv = [v for v in ref.data_vars if v.startswith("pressure_")]
    if pv:
        assert_equivalent(ref[pv], out[pv], rtol=rtol, atol=0.0, atol_by_var=moment_floors(ref, "pressure", rtol, S))
        ref, out = ref.drop_vars(pv), out.drop_vars(pv)
    return ref, out


# (design or scheme, legs, q, precision, W, H): reflecting walls, N = 2 staggered and N = 3
REFLECTING_CASES = (("sweep", 2, {"family": "uniform"}, "float64", 12, 11),
                    ("sweep", 3, {"family": "uniform"}, "float64", 13, 9),
                    ("sweep", 2, {"family": "uniform"}, "float32", 14, 10),
                    ("rows", 2, {"family": "uniform"}, "float64", 12, 11),
                    ("rows", 3, {"family": "binary"}, "float32", 11, 9))
# (design or scheme, legs, pile, precision, W, H): eq. ``eps`` without a cap, on a cap, off-centre
SANDPILE_CASES = (("sweep", 2, {"slope_deg": 40.0}, "float64", 16, 10),
                  ("sweep", 3, {"slope_deg": 45.0, "cap": 3}, "float64", 25, 8),
                  ("rows", 3, {"slope_deg": 45.0, "cap": 3}, "float64", 25, 8),
                  ("rows", 2, {"slope_deg": 45.0, "cap": 2, "center": 9}, "float32", 22, 12))
# (design or scheme, bias, precision): eq. ``epe`` with noise (one draw per grain) and without (no draw)
BIAS_CASES = (("sweep", {"V0": 0.3, "noise": 0.4}, "float64"),
              ("sweep", {"V0": 0.4}, "float64"),
              ("rows", {"V0": 0.5, "noise": 0.2}, "float32"),   # W = 26, W % 4 != 0: wrapped blocks
              ("rows", {"V0": 0.4}, "float64"))


def pile_weight_profile(W, H, legs, pile, B0=0.5):
    """W·<w>(d) on a periodic silo under a pile (eq. ``eps``): W·B0 + the grains of rows 0..d-1 inside it."""
    c = (legs - 1) / 2 / np.tan(np.radians(pile["slope_deg"]))
    x = np.arange(W)[None, :] + 0.5 * (np.arange(H)[:, None] % 2) * (legs % 2 == 0) - pile.get("center", W // 2)
    grains = (np.abs(x) <= c * (np.arange(H)[:, None] + pile.get("cap", 0)) + 1e-9).sum(axis=1)
    return B0 * W + np.cumsum(grains)
