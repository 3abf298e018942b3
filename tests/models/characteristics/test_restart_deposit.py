"""The restart of section ``numerics``: "start afresh with a regular lattice, where the forces are obtained by
averaging over the nearest neighbours belonging to the old lattice" -- read conservatively.

Reading: every old point deposits its force on its two nearest regular sites
with linear (cloud-in-cell) weights, (1 - f) on site i + d and f on
i + d + 1 (ξ = d + f, d = floor ξ), so that both components are conserved;
a new site's force is thus the weighted average of the old points within one
spacing of it.  The kernels write it in gather form (site j scans the old
points that can reach it); this file checks it against the plain scatter.

Tolerance: the gather and ``np.add.at`` add the same terms in different
orders: 1e-15 relative to the site's Σ|parts|.
"""
import numpy as np
import pytest

from grainstress.models.characteristics.numpy import CKernel, Net
from grainstress.models.registry import plan_from_scene

from tests.helpers.characteristics import cscene

W = 20


def kernel(response=True):
    obs = {"response": {"source": 2}} if response else {}
    return CKernel(plan_from_scene(cscene(0.3, restart_depth=2.0, silo={"width": W, "height": 10}, observe=obs)))


def scatter(xi, v):
    """Reference: np.add.at of (1 - f)·v to i + d and f·v to i + d + 1 (mod W), per realisation."""
    out = np.zeros_like(v)
    d = np.floor(xi).astype(int)
    f = xi - d
    for b in range(v.shape[0]):
        i = np.arange(W)
        np.add.at(out[b], (i + d[b]) % W, (1 - f[b]) * v[b])
        np.add.at(out[b], (i + d[b] + 1) % W, f[b] * v[b])
    return out


@pytest.mark.parametrize("spread", [0.4, 3.0, 12.0], ids=["small", "several-sites", "wider-than-half-silo"])
def test_gather_deposit_is_the_cloud_in_cell_scatter(spread):
    rng = np.random.default_rng(3)
    B = 5
    xi = np.sort(rng.uniform(-spread, spread, (B, W)), axis=1)          # ordered, as the network's points are
    xi[:, :3] = np.floor(xi[:, :3])                                      # points exactly on a site (f = 0)
    vals = [rng.normal(size=(B, W)) for _ in range(4)]
    net = Net(xi, rng.normal(size=(B, W)), (vals[0], vals[1]), (vals[2], vals[3]))
    new = kernel().restart(net)
    np.testing.assert_array_equal(new.xi, 0.0)
    np.testing.assert_array_equal(new.eta, 0.0)
    for got, v in zip(new.f + new.g, vals):
        ref = scatter(xi, v)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15 * np.abs(v).sum())
        np.testing.assert_allclose(got.sum(axis=1), v.sum(axis=1), rtol=1e-14)


def test_linear_weights_on_the_two_nearest_sites():
    """Point 7 at ξ = 0.25 puts 3/4 on site 7 and 1/4 on site 8; point 12 at ξ = -1.5 half on sites 10 and 11."""
    xi = np.zeros((1, W))
    xi[0, 7] = 0.25
    xi[0, 12] = -1.5
    ft = np.zeros((1, W))
    ft[0, 7], ft[0, 12] = 1.0, 2.0
    net = Net(xi, np.zeros((1, W)), (np.zeros((1, W)), ft), None)
    new = kernel(response=False).restart(net)
    expect = np.zeros(W)
    expect[7], expect[8] = 0.75, 0.25
    expect[10], expect[11] = 1.0, 1.0
    np.testing.assert_array_equal(new.f[1][0], expect)
