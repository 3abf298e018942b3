"""Shared helpers of the tensorial tests: scenes and a row-by-row driver of the NumPy kernel."""
from __future__ import annotations

import numpy as np

from grainstress.models.tensorial.numpy import TKernel
from grainstress.models.registry import plan_from_scene

from tests.conftest import make_scene


def tscene(model: dict, **sections):
    """A small tensorial scene (see ``tests.conftest.make_scene``) with ``model``."""
    return make_scene(model=model, **sections)


def rows(scene, realisations=None):
    """Yield (t, state of row t, coefficients of row t, state of row t+1, lost) for the loaded channel."""
    k = TKernel(plan_from_scene(scene))
    rs = np.arange(scene.ensemble.realisations if realisations is None else realisations)
    f, _ = k.top(rs)
    for t in range(k.plan.height - 1):
        c = k.coefficients(rs, t)
        new, lost = k.emit(f, c, k.plan.grain_weight)
        yield t, f, c, new, lost
        f = new


def sums(a) -> np.ndarray:
    """Row totals in float64: (batch,)."""
    return np.asarray(a, dtype=np.float64).sum(axis=1)


def abs_sums(*arrays) -> np.ndarray:
    return sum(np.abs(np.asarray(a, dtype=np.float64)).sum(axis=1) for a in arrays)
