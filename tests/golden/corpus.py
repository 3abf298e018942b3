"""The golden corpus: scenes covering every model, effect and backend, and the SHA-256 of every
numeric dataset of their results files.

A redesign must not change results: ``hashes.json`` was recorded before the model-first layout
moved any file, and ``test_golden_corpus.py`` asserts that every recorded dataset still hashes
the same (datasets added since are allowed; a recorded one that vanished or changed fails).

Record again (only when a change of results is intended, and say so in the commit):

    python -m tests.golden.corpus --write
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

HERE = Path(__file__).parent
HASHES = HERE / "hashes.json"

# Observables every q scene asks for (profile, histogram, response, correlation).
_OBS = {"depths": [6, 12], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
        "response": {"depths": [6, 12], "samples": 2}, "correlation": {"max_lag": 4}}
_TOBS = {"depths": [6, 12], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
         "response": {"depths": [6, 12], "samples": 2}, "correlation": {"max_lag": 4}}


def _scene(name, model, backend, precision="float64", width=24, height=12, observe=None, env=None, **extra):
    d = {"name": name, "silo": {"width": width, "height": height, **extra.pop("silo", {})},
         "model": model, "ensemble": {"realisations": 64, "seed": 11, "batch": 32},
         "observe": observe if observe is not None else _OBS,
         "run": {"backend": backend, "precision": precision, "device": "cpu", **extra.pop("run", {})}}
    d.update(extra)
    return {"scene": d, "env": env or {}}


_Q_UNIFORM = {"kind": "q", "legs": 2, "q": {"family": "uniform"}}
_Q3D = {"kind": "q3d", "lattice": "square", "q": {"family": "uniform"}}
_LOBS = {"depths": [1, 4, 8], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True,
         "response": {"depths": [4, 8], "samples": 2}, "correlation": {"max_lag": 3}}
_BAND_RS = {"kind": "random_symmetric", "c0": 0.7, "sigma": 0.15, "tan_psi": 1.5, "distribution": "band", "modes": 5,
            "corr_rows": 3, "antithetic": True}
_PILE_OBS = {"depths": [6, 12], "profile": True, "pressure": True, "histogram": {"bins": 12, "u_max": 4.0}}

CASES = {
    # the q-model, core, every backend and precision; Warp on its REG (narrow), SWEEP and TILE schemes
    "q-uniform-numpy-f64": _scene("q1", _Q_UNIFORM, "numpy"),
    "q-uniform-numpy-f32": _scene("q2", _Q_UNIFORM, "numpy", "float32"),
    "q-uniform-warp-f64-reg": _scene("q3", _Q_UNIFORM, "warp", observe={"depths": [6, 12], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True}),
    "q-uniform-warp-f32-sweep": _scene("q4", _Q_UNIFORM, "warp", "float32", env={"GRAINSTRESS_WARP_SCHEME": "sweep"}),
    "q-uniform-warp-f32-tile": _scene("q5", _Q_UNIFORM, "warp", "float32", width=96,
                                      observe={"depths": [6, 12], "histogram": {"bins": 12, "u_max": 4.0}, "profile": True},
                                      env={"GRAINSTRESS_WARP_SCHEME": "tile"}),
    "q-uniform-taichi-f64": _scene("q6", _Q_UNIFORM, "taichi"),
    "q-uniform-taichi-f32": _scene("q7", _Q_UNIFORM, "taichi", "float32"),
    # q families and N, open sides with outflow, overloads, Philox-7, fields
    "q-N3-binary-open-outflow-numpy": _scene("q8", {"kind": "q", "legs": 3, "q": {"family": "binary"}}, "numpy",
                                             silo={"boundary": "open"}, observe={**_OBS, "outflow": True}),
    "q-N3-binary-open-outflow-warp": _scene("q9", {"kind": "q", "legs": 3, "q": {"family": "binary"}}, "warp",
                                            silo={"boundary": "open"}, observe={**_OBS, "outflow": True}),
    "q-N4-power-taichi-f32": _scene("q10", {"kind": "q", "legs": 4, "q": {"family": "power", "gamma": 0.5}},
                                    "taichi", "float32", load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}),
    "q-bounded-warp-f32-philox7": _scene("q11", {"kind": "q", "legs": 2, "q": {"family": "bounded", "q_max": 0.8}},
                                         "warp", "float32", run={"rng": "philox4x32-7"},
                                         load={"overload": {"kind": "uniform", "B0": 2.0}}),
    "q-arching-numpy-fields": _scene("q12", {"kind": "q", "legs": 2, "q": {"family": "arching", "p_arch": 0.2,
                                                                            "base": {"family": "uniform"}}},
                                     "numpy", observe={**_OBS, "fields": True},
                                     load={"overload": {"kind": "point", "column": 5, "magnitude": 3.0}}),
    # section 2.5: walls, sandpile, bias, pressure
    "q-reflecting-walls-warp": _scene("q13", {"kind": "q", "legs": 3, "q": {"family": "uniform"}}, "warp",
                                      silo={"boundary": "reflecting"}),
    "q-absorbing-walls-taichi": _scene("q14", _Q_UNIFORM, "taichi", silo={"boundary": "absorbing"},
                                       observe={**_OBS, "outflow": True}),
    "q-pile-bias-numpy": _scene("q15", {"kind": "q", "legs": 2, "q": {"family": "fixed"},
                                        "bias": {"V0": 0.3, "noise": 0.4}}, "numpy", width=30,
                                observe=_PILE_OBS, pile={"slope_deg": 45.0, "cap": 1}),
    "q-pile-bias-warp-f32": _scene("q16", {"kind": "q", "legs": 2, "q": {"family": "fixed"},
                                           "bias": {"V0": 0.3, "noise": 0.4}}, "warp", "float32", width=30,
                                   observe=_PILE_OBS, pile={"slope_deg": 45.0, "cap": 1}),
    "q-pile-taichi": _scene("q17", {"kind": "q", "legs": 3, "q": {"family": "uniform"}}, "taichi", width=52,
                            observe=_PILE_OBS, pile={"slope_deg": 40.0, "cap": 2}),
    # the tensorial family
    "three-leg-fixed-numpy": _scene("t1", {"kind": "three_leg", "p": {"kind": "fixed", "value": 0.3},
                                           "tan_psi": 0.8}, "numpy", observe=_TOBS),
    "three-leg-random-warp-f32": _scene("t2", {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0},
                                               "tan_psi": 0.8}, "warp", "float32", observe=_TOBS),
    "three-leg-random-warp-f64-sweep": _scene("t3", {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.5},
                                                     "tan_psi": 1.0}, "warp", observe=_TOBS,
                                              env={"GRAINSTRESS_WARP_SCHEME": "sweep"}),
    "random-symmetric-taichi-f32": _scene("t4", {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.25,
                                                 "distribution": "gaussian", "tan_psi": 1.2}, "taichi", "float32",
                                          observe=_TOBS, load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}),
    "mu-model-numpy-open": _scene("t5", {"kind": "mu_model", "c0": 0.5, "sigma": 0.4, "on": "mu_prime",
                                         "spread_t": 0.7, "spread_x": 0.9}, "numpy", silo={"boundary": "open"},
                                  observe={**_TOBS, "outflow": True}),
    "double-scalar-warp": _scene("t6", {"kind": "double_scalar", "c0": 0.5, "sigma1": 0.2, "sigma2": 0.3,
                                        "corr_rows": 3, "corr_columns": 2}, "warp", observe=_TOBS),
    "de-gennes-side-taichi": _scene("t7", {"kind": "de_gennes", "tan_psi": 1.5,
                                           "eta": {"kind": "random", "mean": 0.6, "sigma": 0.3,
                                                   "distribution": "gaussian", "clip": 2.0},
                                           "eta_prime": {"kind": "random", "mean": 1.0, "sigma": 0.2},
                                           "mu": {"kind": "side", "value": 0.2},
                                           "mu_prime": {"kind": "random", "mean": 0.0, "scale": 0.3, "sigma": 0.5}},
                                    "taichi", observe=_TOBS),
    "three-leg-pile-warp": _scene("t8", {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 0.5},
                                         "tan_psi": 1.0}, "warp", width=30, observe=_PILE_OBS,
                                  pile={"slope_deg": 45.0, "cap": 1}),
    # the characteristics network
    "characteristics-numpy": _scene("c1", {"kind": "characteristics", "c0": 1.0, "delta": 0.1, "restart_depth": 4},
                                    "numpy", observe={"depths": [6, 12], "histogram": {"bins": 12, "u_max": 4.0},
                                                      "profile": True, "response": {"depths": [6, 12], "samples": 2}}),
    "characteristics-warp-f32": _scene("c2", {"kind": "characteristics", "c0": 1.0, "delta": 0.1, "restart_depth": 4},
                                       "warp", "float32",
                                       observe={"depths": [6, 12], "histogram": {"bins": 12, "u_max": 4.0},
                                                "profile": True, "response": {"depths": [6, 12], "samples": 2}}),
    # 2+1 D (added in the tenth session, recorded on the tree before the q3d row kernels' strip addressing
    # changed): the q-model on both lattices, families and samplers, every backend; the tensorial models
    "q3d-square-uniform-numpy": _scene("l1", _Q3D, "numpy", width=8, height=8, observe=_LOBS),
    "q3d-square-uniform-warp-f32": _scene("l2", _Q3D, "warp", "float32", width=16, height=8, observe=_LOBS),
    "q3d-triangular-bounded-open-warp": _scene("l3", {"kind": "q3d", "lattice": "triangular",
                                                      "q": {"family": "bounded", "q_max": 0.5}}, "warp", width=12,
                                               height=9, silo={"boundary": "open"}, observe=_LOBS,
                                               load={"overload": {"kind": "random", "A0": 0.5, "mean": 1.0}}),
    "q3d-square-spacings-warp-f32": _scene("l4", {"kind": "q3d", "lattice": "square",
                                                  "q": {"family": "uniform", "sampler": "spacings"}}, "warp",
                                           "float32", width=16, height=8, observe=_LOBS),
    "q3d-triangular-uniform-taichi": _scene("l5", {"kind": "q3d", "lattice": "triangular",
                                                   "q": {"family": "uniform"}}, "taichi", width=8, height=8,
                                            observe=_LOBS),
    "three-leg-3d-square-warp": _scene("l6", {"kind": "three_leg_3d", "lattice": "square", "tan_psi": 1.2,
                                              "p": {"kind": "uniform", "p_max": 0.6}}, "warp", width=12, height=9,
                                       observe=_LOBS),
    "random-symmetric-3d-triangular-numpy-f32": _scene("l7", {"kind": "random_symmetric_3d", "lattice": "triangular",
                                                              "c0": 0.5, "sigma": 0.2, "tan_psi": 0.9},
                                                       "numpy", "float32", width=10, height=8, observe=_LOBS,
                                                       silo={"boundary": "open"}),
    "three-leg-3d-square-taichi": _scene("l8", {"kind": "three_leg_3d", "lattice": "square", "tan_psi": 1.2,
                                                "p": {"kind": "uniform", "p_max": 0.6}}, "taichi", width=12, height=9,
                                         observe=_LOBS),
    # band-limited noise (issue 17.2's coeff1 scenes): every Warp scheme, ROWS over three strips
    "band-rows-warp-f32": _scene("b1", _BAND_RS, "warp", "float32", width=136, height=12,
                                 env={"GRAINSTRESS_WARP_SCHEME": "rows"}),
    "band-sweep-warp-open": _scene("b2", {**_BAND_RS, "antithetic": False}, "warp", silo={"boundary": "open"},
                                   env={"GRAINSTRESS_WARP_SCHEME": "sweep"}),
    "band-reg-warp-f32": _scene("b3", _BAND_RS, "warp", "float32", width=16, env={"GRAINSTRESS_WARP_SCHEME": "reg"}),
}


@contextmanager
def _environ(env: dict):
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def dataset_hashes(path) -> dict[str, str]:
    """SHA-256 of the bytes (C order, stored dtype) of every numeric dataset in a results file."""
    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "biuf":
            a = np.ascontiguousarray(obj[()])
            out[name] = hashlib.sha256(a.dtype.str.encode() + repr(a.shape).encode() + a.tobytes()).hexdigest()

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out


def run_case(name: str, directory) -> dict[str, str]:
    """Run one corpus case into ``directory`` and return its dataset hashes."""
    import grainstress

    case = CASES[name]
    path = Path(directory) / f"{name}.h5"
    with _environ(case["env"]):
        grainstress.run(grainstress.Scene.from_dict(case["scene"]), path, overwrite=True)
    return dataset_hashes(path)


def main(argv=None) -> int:
    import tempfile

    argv = sys.argv[1:] if argv is None else argv
    names = [a for a in argv if not a.startswith("-")] or list(CASES)
    record = json.loads(HASHES.read_text()) if HASHES.exists() else {}
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            got = run_case(name, tmp)
            if "--write" in argv:
                record[name] = got
                print(f"{name}: {len(got)} datasets recorded")
            else:
                want = record.get(name, {})
                diff = sorted(k for k in want if got.get(k) != want[k])
                bad += bool(diff)
                print(f"{name}: {'OK' if not diff else 'CHANGED ' + ', '.join(diff)}")
    if "--write" in argv:
        HASHES.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
