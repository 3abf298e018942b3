"""The 2+1-D models' Taichi kernels on CUDA reproduce the NumPy reference (q3d and the 2+1-D tensorial model).

Skipped without a CUDA device.  Taichi runs one architecture per process and the CPU tests of a session
initialise it on the CPU, so the cases run in a child pytest process, as in 2D
(``tests/models/q/test_taichi_cuda.py``).  Tolerances: on CUDA, LLVM's NVPTX code generation may contract
a*b + c into one FMA and libdevice's log/exp are not NumPy's, so no state is expected bit for bit:

* float64: rtol = 1e-12 with the cancellation floors of each suite (a grain's value differs by a few ulp
  per row, far below 1e-12 after these <= 9 rows); histogram counts exact;
* float32: the rounding bound of ``tests.models.q3d.equivalence.rtol_f32`` (a few ulp per row, leg by leg,
  doubled for quadratic observables) for the q-model, and for the tensorial model the same form with the
  four inclined legs, 32·4·H·2^-24; up to 8 histogram samples may change bin (the argument of that module).
"""
import numpy as np
import pytest

pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.backends.select import cuda_present  # noqa: E402
from grainstress.testing.equivalence import compare_datasets  # noqa: E402
from tests.helpers.equivalence import enter_taichi_cuda_case, histogram_counts_match, run_cuda_child  # noqa: E402
from tests.models.q3d.equivalence import U32, check, rtol_f32  # noqa: E402
from tests.models.q3d.helpers import scene  # noqa: E402
from tests.models.tensorial3d import test_backend_equivalence as t3  # noqa: E402

CHILD = "GRAINSTRESS_TAICHI_CUDA_3D_CHILD"
pytestmark = [pytest.mark.gpu, pytest.mark.skipif(not cuda_present(), reason="needs a CUDA device")]

Q_CASES = [  # (scene arguments, float32?)
    (dict(width=8, height=7, lattice="square", realisations=70, batch=32,
          overload={"kind": "random", "A0": 0.5}), False),
    (dict(width=9, height=8, lattice="triangular", boundary="open", precision="float32", q={"family": "power",
          "gamma": 0.5}, realisations=40), True),
]


def test_3d_taichi_cuda_cases_in_a_child_process():
    run_cuda_child(__file__, CHILD, "matches_numpy")


@pytest.mark.parametrize("case", range(len(Q_CASES)))
def test_q3d_taichi_cuda_matches_numpy(case):
    enter_taichi_cuda_case(CHILD)
    kw, f32 = Q_CASES[case]
    sc = scene(**kw)
    ref = grainstress.run(sc).dataset
    out = grainstress.run(sc.replace(**{"run.backend": "taichi", "run.device": "cuda"})).dataset
    assert out.attrs["device"] == "cuda"
    legs = 4 if kw["lattice"] == "square" else 3
    rtol = rtol_f32(legs, kw["height"]) if f32 else 1e-12
    check(ref, out, kw["width"], rtol, moved=8 if f32 else 0, exact_samples=False)


@pytest.mark.parametrize("name", list(t3.SCENES))
def test_tensorial3d_taichi_cuda_matches_numpy(name):
    enter_taichi_cuda_case(CHILD)
    d = {**t3.SCENES[name], "ensemble": {"realisations": 40, "seed": 7, "batch": 64}}
    ref = grainstress.run(grainstress.Scene.from_dict(d)).dataset
    d["run"] = {**d["run"], "backend": "taichi", "device": "cuda"}
    out = grainstress.run(grainstress.Scene.from_dict(d)).dataset
    assert out.attrs["device"] == "cuda"
    f32 = d["run"]["precision"] == "float32"
    rtol = 32 * 4 * d["silo"]["height"] * U32 if f32 else 1e-12
    histogram_counts_match(ref, out, 8 if f32 else 0)
    np.testing.assert_allclose(out.response_samples.values, ref.response_samples.values, rtol=rtol,
                               atol=rtol * float(np.abs(ref.response_samples.values).max()))
    floors = t3.floors(ref, rtol)
    skip = [v for v in ref.data_vars if v.startswith("hist_")]
    problems = compare_datasets(ref.drop_vars(skip), out.drop_vars([v for v in skip if v in out]), rtol=rtol,
                                atol=0.0, atol_by_var=floors)
    assert not problems, problems
