"""The Taichi q-model's ``reg`` design (the sweep with its row in registers) gives the sweep's bits.

``reg`` performs the same IEEE operations in the same order as the sweep and the NumPy reference
(:mod:`grainstress.models.q.taichi.register`), so the comparison with the sweep is exact: every
summary, kept row and Philox count equal (tolerance zero). One case also runs the whole pipeline
on ``reg`` against NumPy, with the tolerances of ``test_taichi_equivalence``. The emission
schedule is checked on its own: each leg of each parent reaches its child exactly once, in
increasing k, and a child is written into the row only after every parent at or above its column
has been read (the in-place write is safe).

The cases are small (W <= 12): ``reg`` unrolls the whole row, and Taichi's compile time grows
faster than the code.
"""
import types

import pytest

ti = pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.formulae import lattice  # noqa: E402
from grainstress.models.q.taichi import register  # noqa: E402
from grainstress.models.q.taichi.kernel import QKernel  # noqa: E402
from grainstress.models.q.taichi.program import program  # noqa: E402
from grainstress.models.q.taichi.spec import spec_of  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402

from tests.helpers.equivalence import same_bits  # noqa: E402
from tests.models.q.test_taichi_equivalence import c32, check, scene, taichi_scene  # noqa: E402

CASES = {  # each a distinct specialisation: parities, ragged Philox blocks, outflow, the response channel
    "f64 periodic N2 response fields": dict(width=10, height=10, legs=2, q={"family": "uniform"}, fields=True,
                                            realisations=40, batch=32,
                                            overload={"kind": "random", "A0": 0.5, "mean": 1.0}),
    "f32 open N3 outflow, W % 4 != 0": dict(width=9, height=9, legs=3, q={"family": "bounded", "q_max": 0.6},
                                            boundary="open", precision="float32", realisations=40, batch=32,
                                            response=False, corr=False),
    "f64 periodic N4 fixed, no draw": dict(width=8, height=7, legs=4, q={"family": "fixed"}, realisations=40,
                                           batch=32, response=False, overload={"kind": "point", "column": 3,
                                                                               "magnitude": 2.0}),
}


def _plan(kw):
    return plan_from_scene(taichi_scene(scene(**kw)))


@pytest.mark.parametrize("name", list(CASES))
def test_reg_gives_the_sweeps_bits(name):
    plan = _plan(CASES[name])
    assert register.usable(plan, spec_of(plan))
    R = 40
    sweep = QKernel(plan, "cpu", design="sweep").run_batch(0, R)
    reg = QKernel(plan, "cpu", design="reg").run_batch(0, R)
    same_bits(sweep, reg)
    assert reg.rng_calls == sweep.rng_calls
    if plan.family.draws == 0:
        assert reg.rng_calls == 0


def test_the_pipeline_on_reg_matches_numpy(monkeypatch):
    """``GRAINSTRESS_TAICHI_DESIGN = reg``: every batch of a run (a short last batch, a short last granule)."""
    kw = CASES["f32 open N3 outflow, W % 4 != 0"]
    sc = scene(**kw)
    ref = grainstress.run(sc).dataset
    monkeypatch.setenv("GRAINSTRESS_TAICHI_DESIGN", "reg")
    out = grainstress.run(taichi_scene(sc)).dataset
    check(ref, out, kw["width"], 2 * c32(3, kw["height"]), moved=3, exact_rows=False)


@pytest.mark.parametrize("W,N,periodic", [(8, 2, True), (9, 3, True), (12, 4, True), (9, 3, False),
                                          (10, 2, False), (8, 4, False)])
@pytest.mark.parametrize("parity", [0, 1])
def test_schedule_sends_every_leg_once_in_increasing_k_and_writes_in_place_safely(W, N, periodic, parity):
    order = register.schedule(W, N, parity, periodic)
    assert [p for p, _ in order] == list(range(W - 1, -1, -1))          # parents in decreasing column
    seen, written = [], set()
    for p, children in order:
        for c, legs in children:
            assert c >= p, (c, p)            # parents c, c+1, ... were read before c is overwritten
            assert c not in written
            written.add(c)
            assert [k for _, k in legs] == sorted(k for _, k in legs)
            for q, k in legs:
                assert q >= p                # the parent was split already
                assert (q + lattice.leg_offset(k, N, parity)) % W == c
            seen += [(q, k) for q, k in legs]
    expected = [(q, k) for q in range(W) for k in range(N)
                if periodic or 0 <= q + lattice.leg_offset(k, N, parity) < W]
    assert sorted(seen) == sorted(expected)                              # each leg exactly once
    assert written == set(range(W))


def _stub(plan, device):
    return types.SimpleNamespace(design=None, device=device, plan=plan, spec=spec_of(plan))


def test_auto_never_picks_reg(monkeypatch):
    """reg ran slower than the sweep on an H100 (163 against 172 G/s, benchmarks/RESULTS.md §0): opt-in only."""
    monkeypatch.delenv("GRAINSTRESS_TAICHI_DESIGN", raising=False)
    narrow = _plan(dict(width=32, height=8, legs=2, q={"family": "uniform"}, precision="float32",
                        response=False))
    wide = _plan(dict(width=128, height=8, legs=2, q={"family": "uniform"}, precision="float32",
                      response=False))
    five = _plan(dict(width=16, height=8, legs=5, q={"family": "uniform"}, precision="float32",
                      response=False))
    assert QKernel.design_for(_stub(narrow, "cuda"), 1 << 16) == "sweep"
    assert QKernel.design_for(_stub(narrow, "cuda"), 100) == "rows"      # too few realisations to fill a GPU
    assert QKernel.design_for(_stub(wide, "cuda"), 1 << 16) == "sweep"
    assert QKernel.design_for(_stub(narrow, "cpu"), 1 << 16) == "sweep"
    assert register.usable(narrow, spec_of(narrow))
    assert not register.usable(wide, spec_of(wide))                      # 128 values would spill
    assert not register.usable(five, spec_of(five))                      # N > MAX_LEGS


def test_a_forced_design_is_validated(monkeypatch):
    plan = _plan(dict(width=128, height=8, legs=2, q={"family": "uniform"}, precision="float64"))
    monkeypatch.setenv("GRAINSTRESS_TAICHI_DESIGN", "registers")
    with pytest.raises(ValueError, match="GRAINSTRESS_TAICHI_DESIGN: must be one of sweep, rows, reg"):
        QKernel.design_for(_stub(plan, "cpu"), 64)
    with pytest.raises(ValueError, match=r"design 'reg' needs a float64 row of at most 32 values.*W = 128"):
        program(plan, "cpu", "reg")
