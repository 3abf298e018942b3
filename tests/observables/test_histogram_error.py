"""P(u)'s error bar is the spread between granules of realisations (grainstress/observables/histogram.py).

Tolerances: the merged statistic is Chan's pairwise update, the reference below a two-pass NumPy
std, so they agree to rounding (rtol 1e-9 on numbers of order 1e-2..1).
"""
import h5py
import numpy as np
import pytest

import grainstress
from grainstress.models.registry import make_kernel
from grainstress.observables.histogram import HIST_FRAC, hist_density_sem
from grainstress.observables.moments import GRANULE, stack

BINS, UMAX = 16, 4.0


def scene(**over):
    d = {"silo": {"width": 32, "height": 24}, "ensemble": {"realisations": 10 * GRANULE, "seed": 3, "batch": 64},
         "observe": {"depths": [8, 24], "histogram": {"bins": BINS, "u_max": UMAX}},
         "run": {"backend": "numpy"}}
    d.update(over)
    return grainstress.Scene.from_dict(d)


@pytest.mark.parametrize("model", [{"kind": "q", "q": {"family": "binary"}},
                                   {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}}])
def test_sem_is_the_spread_of_the_granule_fractions(model):
    s = scene(model=model)
    res = grainstress.run(s)
    ds = res.dataset
    # reference: each granule of 32 realisations alone, through the kernel, its fraction of sites per bin
    kernel = make_kernel(s)
    fracs = []
    for r0 in range(0, s.ensemble.realisations, GRANULE):
        c = stack(kernel.run_batch(r0, r0 + GRANULE).granules)["hist_counts"][0].astype(float)
        fracs.append(c[:, 1:-1] / c.sum(axis=1, keepdims=True))
    fracs = np.array(fracs)                                     # (granules, depth, bin)
    du = UMAX / BINS
    want = fracs.std(axis=0, ddof=1) / np.sqrt(len(fracs)) / du
    np.testing.assert_allclose(ds.hist_density_sem.values, want, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(ds.hist_frac_mean.values / du, ds.hist_density.values, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(hist_density_sem(res), ds.hist_density_sem.values)


def test_the_file_round_trips_the_error_and_resumes_to_the_same_bits(tmp_path):
    from tests.conftest import run_interrupted

    s = scene()
    whole = grainstress.run(s, tmp_path / "whole.h5").dataset
    run_interrupted(s, tmp_path / "cut.h5", batches=2)
    resumed = grainstress.run(s, tmp_path / "cut.h5", resume=True).dataset
    np.testing.assert_array_equal(resumed.hist_density_sem.values, whole.hist_density_sem.values)
    back = grainstress.open(tmp_path / "whole.h5").dataset
    np.testing.assert_array_equal(back.hist_density_sem.values, whole.hist_density_sem.values)


def test_a_file_from_before_hist_frac_resumes_without_it(tmp_path):
    from tests.conftest import run_interrupted

    s = scene()
    path = tmp_path / "old.h5"
    run_interrupted(s, path, batches=2)
    with h5py.File(path, "r+") as f:                     # as an older grainstress wrote it
        for name in [n for n in f if n.startswith(HIST_FRAC) or n == "hist_density_sem"]:
            del f[name]
        del f[f"merge_tree/{HIST_FRAC}"]
    res = grainstress.run(s, path, resume=True)
    assert HIST_FRAC not in res.state and "hist_density_sem" not in res.dataset
    assert hist_density_sem(res) is None
    whole = grainstress.run(s).dataset                    # the counts themselves are unaffected
    np.testing.assert_array_equal(res.dataset.hist_counts.values, whole.hist_counts.values)
