"""The Warp backend (CPU device) of the 2+1-D q-model reproduces the NumPy reference, observable by observable.

Tolerances: :mod:`tests.models.q3d.equivalence`.  Each case compiles one Warp module (~20 s on
CPU), so two cases cover both lattices, both sides, both precisions, the families with and without
logarithms, the random overload, every observer, several strips and line segments per layer (a
partial last segment) and short last granules; the thread geometry is shrunk (one Philox block per
strip) so that every halo and wrap occurs on a small layer.  Batch size and run-to-run: the same bits.
``GRAINSTRESS_WARP_TEST_DEVICE=cuda`` runs the cases on CUDA, where libdevice's log/exp and FMA
contraction make the float64 state agree to rtol rather than bit for bit.
"""
import os

import pytest

warp = pytest.importorskip("warp")

import grainstress  # noqa: E402
from grainstress.models.q3d.warp import kernel as wk  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.testing.equivalence import assert_equivalent  # noqa: E402
from tests.models.q3d.equivalence import check, rtol_f32  # noqa: E402
from tests.models.q3d.helpers import scene  # noqa: E402

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")


def run_both(sc, monkeypatch, strip_calls=1, segment=3, chunk=None):
    monkeypatch.setattr(wk.Q3Kernel, "strip_calls", strip_calls)
    monkeypatch.setattr(wk.Q3Kernel, "segment", segment)
    if chunk:
        monkeypatch.setattr(wk.Q3Kernel, "max_rows_per_chunk", chunk)
    ref = grainstress.run(sc).dataset
    wsc = sc.replace(**{"run.backend": "warp", "run.device": DEVICE})
    k = make_kernel(wsc)
    assert k.spec.nstrips > 1 and k.spec.nsegments > 1
    out = grainstress.run(wsc).dataset
    assert (ref.attrs["backend"], out.attrs["backend"]) == ("numpy", "warp")
    return ref, out, wsc


def test_warp_f64_square_periodic_uniform_matches_numpy(monkeypatch):
    sc = scene(width=8, height=7, lattice="square", realisations=70, batch=32)
    ref, out, wsc = run_both(sc, monkeypatch, chunk=3)
    # on CUDA libdevice's log is not NumPy's (one ulp apart, as in 2D): the samples agree to rtol, not
    # bit for bit (measured on an H100: 7 of 384 samples, 2.8e-16 relative at most)
    check(ref, out, 8, 1e-12, exact_samples=DEVICE == "cpu")
    again = grainstress.run(wsc.replace(**{"ensemble.batch": 64})).dataset
    assert_equivalent(out, again, rtol=0.0, atol=0.0)


def test_warp_f32_triangular_open_power_random_overload_matches_numpy(monkeypatch):
    sc = scene(width=8, height=9, lattice="triangular", q={"family": "power", "gamma": 0.5}, boundary="open",
               precision="float32", realisations=40, overload={"kind": "random", "A0": 0.5, "mean": 1.0})
    ref, out, _ = run_both(sc, monkeypatch)
    check(ref, out, 8, rtol_f32(3, 9), moved=8, exact_samples=False)


@pytest.mark.parametrize("lattice, boundary, precision", [("square", "periodic", "float64"),
                                                          ("triangular", "open", "float32")])
def test_prefetching_the_next_line_keeps_every_bit(lattice, boundary, precision, monkeypatch):
    """``Q3Kernel.prefetch`` (the row kernels load line l + 1's parents while they split line l,
    :func:`grainstress.models.q3d.warp.site.line_loader`) reads the same parents in the same order: every
    dataset is the same bits as the default path's, with a response, open sides and a partial last segment."""
    sc = scene(width=8, height=9, lattice=lattice, boundary=boundary, precision=precision, realisations=40,
               q={"family": "bounded", "q_max": 0.5}).replace(**{"run.backend": "warp", "run.device": DEVICE})
    monkeypatch.setattr(wk.Q3Kernel, "strip_calls", 1)
    monkeypatch.setattr(wk.Q3Kernel, "segment", 3)
    monkeypatch.setattr(wk.Q3Kernel, "prefetch", False)
    plain = grainstress.run(sc).dataset
    monkeypatch.setattr(wk.Q3Kernel, "prefetch", True)
    assert make_kernel(sc).spec.prefetch
    assert_equivalent(plain, grainstress.run(sc).dataset, rtol=0.0, atol=0.0)


@pytest.mark.parametrize("q, precision, on", [({"family": "fixed"}, "float32", True),
                                               ({"family": "binary"}, "float32", True),
                                               ({"family": "uniform", "sampler": "spacings"}, "float32", True),
                                               ({"family": "uniform"}, "float32", False),
                                               ({"family": "fixed"}, "float64", False)])
def test_prefetch_is_chosen_where_it_was_measured_to_pay(q, precision, on):
    """By default (``Q3Kernel.prefetch = None``) the row kernels prefetch in float32 for the families that
    draw little per grain, and not for the exponential sampler or in float64 (the H200 probe of RESULTS §0)."""
    sc = scene(width=8, height=5, lattice="square", precision=precision, q=q, realisations=8).replace(
        **{"run.backend": "warp", "run.device": DEVICE})
    assert make_kernel(sc).spec.prefetch is on
