"""Absent effects cost nothing in the Warp kernels: the PTX of ``step`` and ``top`` (compiled for sm_90 by
Warp's NVRTC, no GPU needed: :mod:`grainstress.testing.ptx`) carries only what the scene asks for.

* Philox (an integer ``xor.b32`` per round and word pair: none in the emission itself) appears in
  ``step`` only when a coefficient is drawn per grain, and in ``top`` only for the random overload
  or a drawn coefficient;
* without a response channel ``step`` stores exactly half the values it stores with one
  (F_t, F_x, F_y against those plus g_t, g_x, g_y), and a fixed-p ``step`` keeps no coefficient;
* no local memory (no register spill, no dynamically indexed local array) in any of them.
"""
import collections

import pytest

import grainstress
from grainstress.models.registry import plan_from_scene

wp = pytest.importorskip("warp")


def ptx_ops(model, response=False, overload="none"):
    from grainstress.models.tensorial3d.spec import make_spec
    from grainstress.models.tensorial3d.warp.kernels import build
    from grainstress.testing.ptx import module_ptx

    d = {"silo": {"width": 64, "height": 8}, "ensemble": {"realisations": 32}, "model": model,
         "load": {"overload": {"kind": "random", "A0": 1.0} if overload == "random" else {"kind": overload}},
         "observe": {"profile": False}, "run": {"backend": "warp", "precision": "float32"}}
    if response:
        d["observe"]["response"] = {"depths": [8]}
    k = build(make_spec(plan_from_scene(grainstress.Scene.from_dict(d))))
    return {name.split("__locals__")[1].split("_")[0]: collections.Counter(ops)
            for name, (ops, _) in module_ptx(k.module).items()}


def count(ops, prefix):
    return sum(v for op, v in ops.items() if op.startswith(prefix))


FIXED = {"kind": "three_leg_3d", "p": 0.3}
DRAWN = {"kind": "three_leg_3d", "p": {"kind": "uniform", "p_max": 0.5}}


def test_philox_only_where_a_draw_is_asked_for():
    plain, drawn, overload = ptx_ops(FIXED), ptx_ops(DRAWN), ptx_ops(FIXED, overload="random")
    assert count(plain["step"], "xor") == 0 and count(plain["top"], "xor") == 0
    assert count(drawn["step"], "xor") >= 20 and count(drawn["top"], "xor") >= 20
    assert count(overload["step"], "xor") == 0 and count(overload["top"], "xor") >= 20
    for ops in (plain, drawn, overload):
        for kernel in ("step", "top"):
            assert count(ops[kernel], "ld.local") + count(ops[kernel], "st.local") == 0, kernel


def test_the_response_channel_and_the_coefficient_cost_stores_only_when_asked_for():
    plain, resp = ptx_ops(FIXED), ptx_ops(FIXED, response=True)
    assert count(resp["step"], "st.global") == 2 * count(plain["step"], "st.global") > 0
    assert count(resp["top"], "st.global") == 2 * count(plain["top"], "st.global")
