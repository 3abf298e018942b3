"""The no-tension rules (``model.no_tension``) on Warp and Taichi reproduce the NumPy reference.

The rule is written once (:mod:`grainstress.models.tensorial.formulae.emission`) and bound on
every backend (:mod:`grainstress.models.tensorial.warp.tension`,
:mod:`grainstress.models.tensorial.taichi.tension`); its decisions (which leg opens, whether
the grain rests on one leg) are comparisons of legs that every backend computes with the same
IEEE operations in the same order, so in scenes without transcendental functions (constant,
side-textured and uniform-law coefficients, the three-leg p) the decisions and the state are
the same bits, and the harnesses of ``test_warp_equivalence`` / ``test_taichi_equivalence``
apply unchanged: float64 ``rtol = 1e-12`` for the statistics (their summation order differs;
floors from the natural scale of each observable, see those modules), histogram counts exact.
Cases (each one Warp module or Taichi kernel to compile, 5-20 s on a shared CPU, so each rule
meets each backend and each model family once): the three-leg model with p uniform in [0, 1]
(open sides and outflow on Warp, the tangent response channel, fields) and the random symmetric model with
d_t = 0.2 (periodic, uniform noise over 2 x 3 blocks); Warp's register scheme and its strip
scheme (halos, wrapped halos, chunks of rows); Taichi's sweep and, bit for bit, its row-parallel
design.  The rule sits in the per-parent function every scheme and design shares.
"""
import pytest

pytest.importorskip("warp")
pytest.importorskip("taichi")

import grainstress  # noqa: E402
from grainstress.models.registry import plan_from_scene  # noqa: E402

from tests.models.tensorial import test_taichi_equivalence as te  # noqa: E402
from tests.models.tensorial import test_warp_equivalence as we  # noqa: E402
from tests.helpers.equivalence import same_bits  # noqa: E402

THREE_LEG = {"kind": "three_leg", "p": {"kind": "uniform", "p_max": 1.0}, "tan_psi": 0.9}
RW = {"kind": "random_symmetric", "c0": 0.5, "sigma": 0.5, "spread_t": 0.2, "corr_rows": 3, "corr_columns": 2}


def _no_negatives(ds) -> None:
    """No negative σzz under a rule (exactly; ``test_no_tension``)."""
    assert (ds.hist_negative_fraction.values == 0.0).all()


def test_warp_three_leg_open_legs_open_sides_response_fields(monkeypatch):
    W = 13
    sc = we.scene({**THREE_LEG, "no_tension": "open_legs"}, W, 16, boundary="open", fields=True,
                  overload={"kind": "random", "A0": 0.5, "mean": 1.0})
    ref, out = we.run_both(sc, monkeypatch, scheme="reg")
    we.check(ref, out, W, 1e-12)
    _no_negatives(ref)


def test_warp_random_symmetric_arch_rows_scheme(monkeypatch):
    W = 19
    sc = we.scene({**RW, "no_tension": "arch"}, W, 12, overload={"kind": "uniform", "B0": 1.0})
    ref, out = we.run_both(sc, monkeypatch, scheme="rows", strip=4, chunk=5)
    we.check(ref, out, W, 1e-12)


def test_taichi_three_leg_arch_response_fields_both_designs():
    # periodic: with open sides the tangent response leaves through them (mass 0.04 per half at depth
    # 16) and the per-realisation peak variances, ratios to that mass, lose the harness's floors
    W = 13
    sc = te.scene({**THREE_LEG, "no_tension": "arch"}, width=W, height=16, fields=True,
                  overload={"kind": "random", "A0": 0.5, "mean": 1.0}, realisations=40, batch=32)
    ref, out = te.run_both(sc)
    te.check(ref, out, W, 1e-12)
    _no_negatives(ref)
    plan = plan_from_scene(te.on_taichi(sc))
    same_bits(te.TKernel(plan, "cpu", design="sweep").run_batch(0, 40),
              te.TKernel(plan, "cpu", design="rows").run_batch(0, 40))


def test_taichi_random_symmetric_open_legs_periodic():
    W = 15
    sc = te.scene({**RW, "no_tension": "open_legs"}, width=W, height=12, realisations=40, batch=32)
    ref, out = te.run_both(sc)
    te.check(ref, out, W, 1e-12)


def test_the_scenes_above_pull_without_the_rule():
    """Without the rule these scenes have tensile legs, so the rule acted in every case above."""
    from tests.models.tensorial.test_no_tension import drive

    for model in (THREE_LEG, RW):
        sc = grainstress.Scene.from_dict({"silo": {"width": 14, "height": 12}, "model": {**model, "no_tension": "open_legs"},
                                          "ensemble": {"realisations": 8, "seed": 7}})
        opened = sum(int((side != 0).sum()) for *_, (side, full), k in drive(sc))
        assert opened > 20
