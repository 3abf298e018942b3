"""Weight conservation on every row (eq. ``liudiscret``: Σ_k q_k = 1 for every grain).

Periodic sides: row total(t+1) = row total(t) + W·w_g exactly, up to rounding.
Open sides: the outflow closes the balance.  Tolerance in float64: 1e-12
relative (each child sums N + 1 terms; the accumulated rounding of a row
total is a few ulps of the total).  In float32 the bound is derived: each
grain's emission (remainder leg) is exact to 1 ulp and each child adds
N + 1 terms, so |error of a row total| <= (N + 2)·eps32·Σ|w|.
"""
import numpy as np
import pytest

from grainstress.models.q.numpy import QKernel
from grainstress.models.registry import plan_from_scene

FAMILIES = [
    {"family": "uniform"}, {"family": "power", "gamma": 0.5}, {"family": "bounded", "q_max": 0.7},
    {"family": "binary"}, {"family": "fixed"},
    {"family": "arching", "p_arch": 0.3, "base": {"family": "power", "gamma": 2.0}},
]


def row_balances(scene):
    k = QKernel(plan_from_scene(scene))
    p = k.plan
    rs = np.arange(scene.ensemble.realisations)
    w, _ = k.top(rs)
    worst = 0.0
    for t in range(p.height - 1):
        T = k.split(k.fractions(rs, t), w)
        new, lost = k.emit(T, t, p.grain_weight)
        before = w.astype(np.float64).sum(axis=1)
        after = new.astype(np.float64).sum(axis=1)
        out = 0.0 if lost is None else lost.sum(axis=1)
        gap = np.abs(after - (before + p.width * p.grain_weight - out))
        worst = max(worst, float((gap / np.abs(new).astype(np.float64).sum(axis=1)).max()))
        w = new
    return worst


@pytest.mark.parametrize("boundary", ["periodic", "open"])
@pytest.mark.parametrize("legs", [2, 3, 5])
@pytest.mark.parametrize("q", FAMILIES, ids=[f["family"] for f in FAMILIES])
def test_weight_conserved_on_every_row_float64(scene_factory, q, legs, boundary):
    s = scene_factory(silo={"width": 24, "height": 40, "boundary": boundary}, model={"legs": legs, "q": q},
                      load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}},
                      ensemble={"realisations": 8})
    assert row_balances(s) <= 1e-12


@pytest.mark.parametrize("legs", [2, 3])
def test_weight_conserved_float32_to_rounding_bound(scene_factory, legs):
    s = scene_factory(silo={"width": 32, "height": 200, "boundary": "open"},
                      model={"legs": legs, "q": {"family": "uniform"}},
                      ensemble={"realisations": 8}, run={"precision": "float32"})
    assert row_balances(s) <= (legs + 2) * np.finfo(np.float32).eps


def test_open_sides_lose_weight_counted_as_outflow(scene_factory):
    import grainstress
    s = scene_factory(silo={"width": 8, "height": 30, "boundary": "open"}, observe={"outflow": True},
                      ensemble={"realisations": 20})
    ds = grainstress.run(s).dataset
    total_out = ds.outflow_mean.sum("side")
    # everything injected (W·H grains) is either in the bottom row or has left through the sides
    injected = s.silo.width * s.silo.height * s.load.grain_weight
    bottom = ds.profile_mean.sel(depth=30) * s.silo.width
    assert float(total_out.sum()) > 0
    assert abs(float(bottom + total_out.sum()) - injected) <= 1e-12 * injected
