"""The Taichi backend on CUDA reproduces the NumPy reference (all three kernel designs: sweep, rows, reg).

Skipped without a CUDA device.  Taichi runs one architecture per process
(:mod:`grainstress.backends.taichi.runtime`), and the CPU tests of the same
session initialise it on the CPU, so the cases run in a child pytest process
(:func:`test_taichi_cuda_cases_in_a_child_process`); in the parent they are
skipped.

Tolerances are those of ``test_taichi_equivalence`` with one difference: on
CUDA the log/exp of libdevice and LLVM's NVPTX code generation (which may
contract a*b + c into one FMA) are not NumPy's operations, so no result is
expected bit for bit: float64 within rtol = 1e-12 (plus the cancellation
floors), float32 within the rounding bound c32 = (N + 3)·2^-23·H for every
family, histogram counts within ``moved`` values changing bin.
"""
import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.backends.select import cuda_present  # noqa: E402
from grainstress.models.q.taichi.kernel import QKernel  # noqa: E402

from tests.helpers.equivalence import enter_taichi_cuda_case, run_cuda_child  # noqa: E402  (same directory)
from tests.models.q.test_taichi_equivalence import c32, check, scene  # noqa: E402

CHILD = "GRAINSTRESS_TAICHI_CUDA_CHILD"
pytestmark = [pytest.mark.gpu, pytest.mark.skipif(not cuda_present(), reason="needs a CUDA device")]

CASES = [  # (scene arguments, relative bound, moved)
    (dict(width=16, height=12, legs=2, q={"family": "uniform"}, fields=True,
          overload={"kind": "random", "A0": 0.5, "mean": 1.0}), 1e-12, 0),
    (dict(width=13, height=10, legs=3, q={"family": "power", "gamma": 0.5}, boundary="open",
          overload={"kind": "uniform", "B0": 2.0}), 1e-12, 0),
    (dict(width=21, height=12, legs=5, q={"family": "uniform"}, precision="float32"), 2 * c32(5, 12), 3),
    (dict(width=18, height=14, legs=2, q={"family": "binary"}, boundary="open", precision="float32",
          overload={"kind": "point", "column": 3, "magnitude": 2.0}), 2 * c32(2, 14), 3),
]


def test_taichi_cuda_cases_in_a_child_process():
    run_cuda_child(__file__, CHILD, "matches_numpy")


@pytest.mark.parametrize("design", ["sweep", "rows", "reg"])
@pytest.mark.parametrize("case", range(len(CASES)))
def test_taichi_cuda_matches_numpy(case, design, monkeypatch):
    kw, c, moved = CASES[case]
    sc = scene(**kw)
    if design == "reg":
        from grainstress.models.q.taichi import register
        from grainstress.models.q.taichi.spec import spec_of
        from grainstress.models.registry import plan_from_scene
        plan = plan_from_scene(sc.replace(**{"run.backend": "taichi"}))
        if not register.usable(plan, spec_of(plan)):
            pytest.skip(f"reg does not apply (N = {plan.legs} > {register.MAX_LEGS} or the row is too wide)")
    enter_taichi_cuda_case(CHILD, monkeypatch, QKernel, design)
    ref = grainstress.run(sc).dataset
    out = grainstress.run(sc.replace(**{"run.backend": "taichi", "run.device": "cuda"})).dataset
    assert out.attrs["device"] == "cuda"
    check(ref, out, kw["width"], c, moved=moved, exact_rows=False)
