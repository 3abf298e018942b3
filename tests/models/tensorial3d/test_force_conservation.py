"""Every parent emits exactly what it holds: F_t, F_x and F_y are conserved row by row to rounding.

The emission rule (``models/tensorial3d/formulae/emission.py``) gives the vertical leg the
remainder of each component, so on a periodic layer the row sums obey exactly
Σ F_t(t + 1) = Σ F_t(t) + W²·w_g and Σ F_h(t + 1) = Σ F_h(t) (= 0 from a top row without shear).
Tolerance: the rounding of the sums, (n + 3)·eps·Σ(|F_t| + |F_x| + |F_y|) per row (each grain's
n + 1 legs and its child's n + 2 terms are one rounding each), eps of the state precision.
"""
import numpy as np
import pytest

from grainstress.models.registry import plan_from_scene
from grainstress.models.tensorial3d.numpy import T3Kernel

from tests.conftest import make_scene

MODELS = {
    "three-leg-square-random-p": {"kind": "three_leg_3d", "lattice": "square", "tan_psi": 1.3,
                                  "p": {"kind": "uniform", "p_max": 1.0}},
    "three-leg-triangular-p0": {"kind": "three_leg_3d", "lattice": "triangular", "tan_psi": 0.8, "p": 0.0},
    "random-symmetric-triangular": {"kind": "random_symmetric_3d", "lattice": "triangular", "c0": 0.55,
                                    "sigma": 0.3, "spread_t": 0.8, "spread_h": 0.9},
}


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("name", list(MODELS))
def test_rows_conserve_every_force_component_to_rounding(name, precision):
    s = make_scene(model=MODELS[name], silo={"width": 12, "height": 24},
                   load={"grain_weight": 1.0, "overload": {"kind": "random", "A0": 2.0}},
                   ensemble={"realisations": 4}, run={"precision": precision})
    k = T3Kernel(plan_from_scene(s))
    rs = np.arange(4)
    f, _ = k.top(rs)
    eps, n, W = np.finfo(k.real).eps, k.plan.star.n, 12
    for t in range(s.silo.height - 1):
        new = k.emit(f, k.coefficients(rs, t), k.plan.grain_weight)
        scale = sum(np.abs(np.asarray(c, np.float64)).sum(axis=(1, 2)) for c in f) + W * W
        tol = (n + 3) * eps * scale
        old, nxt = ([np.asarray(c, np.float64).sum(axis=(1, 2)) for c in x] for x in (f, new))
        assert np.all(np.abs(nxt[0] - old[0] - W * W * 1.0) <= tol), (t, nxt[0] - old[0] - W * W)
        for comp in (1, 2):
            assert np.all(np.abs(nxt[comp] - old[comp]) <= tol), (t, comp, nxt[comp] - old[comp])
        f = new
