"""The Taichi backend (CPU) of the 2+1-D q-model reproduces the NumPy reference, observable by observable.

Tolerances: :mod:`tests.models.q3d.equivalence`.  Two cases cover both lattices, both sides, both
precisions, a width that splits a Philox block (W = 7: ragged last blocks, which Warp does not run),
the families with and without logarithms, the uniform overload, every observer and short last
granules; the batch size does not change a bit.
"""
import pytest

pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.testing.equivalence import assert_equivalent  # noqa: E402
from tests.models.q3d.equivalence import check, rtol_f32  # noqa: E402
from tests.models.q3d.helpers import scene  # noqa: E402


def run_both(sc):
    ref = grainstress.run(sc).dataset
    tsc = sc.replace(**{"run.backend": "taichi", "run.device": "cpu"})
    out = grainstress.run(tsc).dataset
    assert (ref.attrs["backend"], out.attrs["backend"]) == ("numpy", "taichi")
    return ref, out, tsc


def test_taichi_f64_square_periodic_ragged_width_matches_numpy():
    sc = scene(width=7, height=7, lattice="square", q={"family": "binary"}, realisations=70, batch=32,
               overload={"kind": "uniform", "B0": 1.5})
    ref, out, tsc = run_both(sc)
    check(ref, out, 7, 1e-12)
    again = grainstress.run(tsc.replace(**{"ensemble.batch": 64})).dataset
    assert_equivalent(out, again, rtol=0.0, atol=0.0)


def test_taichi_f32_triangular_open_uniform_matches_numpy():
    sc = scene(width=8, height=9, lattice="triangular", boundary="open", precision="float32", realisations=40)
    ref, out, _ = run_both(sc)
    check(ref, out, 8, rtol_f32(3, 9), moved=8, exact_samples=False)
