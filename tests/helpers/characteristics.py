"""Shared helpers of the characteristics-network tests: scenes and a generation-by-generation driver."""
from __future__ import annotations

import numpy as np

from grainstress.models.characteristics.numpy import CKernel
from grainstress.models.registry import plan_from_scene

from tests.conftest import make_scene


def cscene(delta=0.0, c0=1.0, restart_depth=None, **sections):
    """A small characteristics scene (see ``tests.conftest.make_scene``)."""
    model = {"kind": "characteristics", "c0": c0, "delta": delta}
    if restart_depth is not None:
        model["restart_depth"] = restart_depth
    return make_scene(model=model, **sections)


def generations(scene, realisations=None):
    """Yield (n, parents, c, children, arch, restarted) for n = 0 .. height-2 on the NumPy kernel.

    ``children`` is generation n+1 after its restart (when ``restarted``); ``born`` (the children
    before the restart) is ``children.born``.
    """
    k = CKernel(plan_from_scene(scene))
    rs = np.arange(scene.ensemble.realisations if realisations is None else realisations)
    net = k.top(rs)
    for n in range(k.plan.height - 1):
        c = k.speeds(rs, n)
        born, arch = k.step(net, c)
        restarted = k.plan.restarts_at(n + 1)
        new = k.restart(born) if restarted else born
        new.born = born
        yield n, net, c, new, arch, restarted
        net = new


def positions(net, n):
    """Physical (x, t) of generation n's points: x = i + n/2 + ξ (unwrapped), t = n·τ0 + η (τ0 from the caller)."""
    W = net.xi.shape[1]
    return np.arange(W)[None, :] + 0.5 * n + net.xi.astype(np.float64)


def sums(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).sum(axis=1)


def abs_sums(*arrays) -> np.ndarray:
    return sum(np.abs(np.asarray(a, dtype=np.float64)).sum(axis=1) for a in arrays)
