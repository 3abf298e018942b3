"""One equivalence harness for every model: each compiled backend the registry lists for a model runs the
model's matrix scene in float64 on every device present and reproduces the NumPy reference.

The matrix is read from the registry (:data:`grainstress.models.registry.ENTRIES`), so a new model is
in it as soon as it is registered with a compiled backend, and the first test fails until it has a scene
in :data:`SCENES`.
The scheme-specific cases (Warp REG/TILE/ROWS, Taichi sweep/rows, float32 rounding bounds) stay in the
per-model files beside this one (``tests/models/<model>/test_*_equivalence.py``).

Tolerance (float64, |backend - numpy| <= atol + rtol·|numpy| element-wise), the bound of those files:
the state is the same IEEE arithmetic in the same order, so the only differences come from the order of
the float64 statistics sums: ``rtol = 1e-12`` (>= n·eps for the n <= 32·40 terms of a granule sum).
Where a result is a cancellation of terms of size S, the error is absolute: ``atol = rtol·S`` for means
and sems, ``rtol·S²`` for variances, ``rtol·n·S²`` for M2 (n the largest count), with S the natural scale
of the observable, max(max|mean| + max √var, 1): max <w> for the profile, √C(0) for <δw>, and at least
one unit of the observable (a grain weight, a column spacing, u = 1), which is the scale of quantities
that vanish by symmetry (the centroid of a symmetric response is 0 ± 1e-16 columns); for derived
variables, rtol times the largest scale² of the file.  Counts are exact.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

import grainstress
from grainstress.backends.select import cuda_present
from grainstress.models import registry
from grainstress.testing.equivalence import assert_equivalent
from tests.helpers.equivalence import moment_floors

RTOL = 1e-12
_OBS = {"depths": [4, 10], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
        "response": {"depths": [4, 10], "samples": 2}}

# one float64 scene per registry entry (its name), exercising its main observables and a random load
SCENES = {
    "q": {"silo": {"width": 20, "height": 10, "boundary": "open"},
          "model": {"kind": "q", "legs": 3, "q": {"family": "uniform"}},
          "load": {"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}},
          "observe": {**_OBS, "correlation": {"max_lag": 4}, "outflow": True}},
    "tensorial": {"silo": {"width": 20, "height": 10},
                  "model": {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.25, "distribution": "gaussian",
                            "tan_psi": 1.2},
                  "observe": {**_OBS, "correlation": {"max_lag": 4}}},
    "q3d": {"silo": {"width": 8, "height": 10, "boundary": "open"},
            "model": {"kind": "q3d", "lattice": "triangular", "q": {"family": "uniform"}},
            "load": {"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}},
            "observe": {**_OBS, "correlation": {"max_lag": 3}}},
    "tensorial3d": {"silo": {"width": 8, "height": 6},
                    "model": {"kind": "three_leg_3d", "lattice": "triangular", "tan_psi": 1.0,
                              "p": {"kind": "uniform", "p_max": 1.0}},
                    "observe": {"depths": [3, 6], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
                                "response": {"depths": [3, 6], "samples": 2}}},
    "characteristics": {"silo": {"width": 20, "height": 10},
                        "model": {"kind": "characteristics", "c0": 1.0, "delta": 0.1, "restart_depth": 2.0},
                        "observe": _OBS},
}


def _devices():
    return ["cpu"] + (["cuda"] if cuda_present() or os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE") == "cuda" else [])


def _cases():
    for e in registry.ENTRIES:
        for backend in e.kernels:
            if backend == "numpy":
                continue
            for device in _devices():
                marks = [pytest.mark.gpu] if device == "cuda" else []
                yield pytest.param(e.name, backend, device, id=f"{e.name}-{backend}-{device}", marks=marks)


def test_every_registered_model_has_a_matrix_scene():
    compiled = {e.name for e in registry.ENTRIES if set(e.kernels) - {"numpy"}}
    assert compiled <= set(SCENES), f"add a scene for {sorted(compiled - set(SCENES))} to SCENES"


def _floors(ref) -> dict:
    atol, big = {}, 1.0
    for name in ref.data_vars:
        if name.endswith("_mean") and f"{name[:-5]}_var" in ref and f"{name[:-5]}_n" in ref:
            key = name[:-5]
            s = float(np.nanmax(np.abs(ref[name].values)) + np.sqrt(np.nanmax(np.abs(ref[f"{key}_var"].values))))
            s = max(s, 1.0)
            atol.update(moment_floors(ref, key, RTOL, s))
            big = max(big, s * s)
    for name in ref.data_vars:
        atol.setdefault(name, RTOL * big)
    return atol


@pytest.mark.parametrize("model, backend, device", list(_cases()))
def test_backend_reproduces_the_numpy_reference_in_float64(model, backend, device):
    d = {**SCENES[model], "ensemble": {"realisations": 70, "seed": 5, "batch": 64},
         "run": {"backend": "numpy", "precision": "float64"}}
    scene = grainstress.Scene.from_dict(d)
    ref = grainstress.run(scene).dataset
    out = grainstress.run(scene.replace(**{"run.backend": backend, "run.device": device})).dataset
    assert (out.attrs["backend"], out.attrs["device"]) == (backend, device)
    for name in ref.data_vars:     # counts are exact
        if ref[name].dtype.kind in "iu":
            np.testing.assert_array_equal(ref[name].values, out[name].values, err_msg=name)
    assert_equivalent(ref, out, rtol=RTOL, atol=0.0, atol_by_var=_floors(ref))
