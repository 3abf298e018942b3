"""Report figure ``restarts`` (grainstress/report/restart_figures.py): its data show what the restart
readings do (grainstress/theory/NOTES.md reading 34).

Error bars: ``var_u_sem_*`` is the standard error over granules of 32 realisations (4 at CI size,
16 under ``--full``); cuts of 5 combined errors where a difference must show.  The conservation
check is exact to rounding: the mean force of a conservative reading is d·w_g (1e-9 relative: sums
of ~10⁴ terms of O(d) in float64).
"""
import numpy as np
import pytest

from grainstress.report.restart_figures import READINGS, restarts

CONSERVATIVE = [n for n, _ in READINGS if n != "nearest"]


@pytest.fixture(scope="module")
def data(tmp_path_factory, full):
    return restarts("full" if full else "ci", tmp_path_factory.mktemp("restarts")).data


def key(name):
    return name.replace("/", "_")


def bottom(d, name):
    return d[f"var_u_{key(name)}"][-1], d[f"var_u_sem_{key(name)}"][-1]


def test_conservative_readings_keep_the_mean_force_and_nearest_loses_it(data):
    for name in CONSERVATIVE:
        assert abs(float(data[f"mean_ratio_{key(name)}"]) - 1.0) < 1e-9, name
    assert float(data["mean_ratio_nearest"]) < 0.9                   # 0.58 measured at 400a


def test_default_reading_keeps_broadening(data):
    v, e = data["var_u_cic"], data["var_u_sem_cic"]
    half = len(v) // 2 - 1                                            # the cycle ending at T/2
    assert v[-1] - v[half] > 5 * np.hypot(e[-1], e[half]), (v[half], v[-1])


def test_nearest_conservative_is_the_network_without_smoothing(data):
    v, _ = bottom(data, "nearest_conservative")
    for name in ("cic", "cic/reset", "cic_staggered", "cic_staggered/reset"):
        assert v > 10 * bottom(data, name)[0], name


def test_staggered_reset_is_the_narrowest_conservative_reading(data):
    v, e = bottom(data, "cic_staggered/reset")
    for name in ("cic", "cic_staggered"):
        w, f = bottom(data, name)
        assert w - v > 5 * np.hypot(e, f), name
    assert float(data["negative_cic_staggered_reset"]) < float(data["negative_cic"])
