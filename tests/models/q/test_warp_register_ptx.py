"""The register schemes compile to what they were designed to be (PTX for sm_90, built without a GPU).

REG keeps a narrow silo's row in registers with every column index a compile-time constant, and runs
the site observers after the emission (models/q/warp/register.py).  Checked on the PTX of the
histogram-only benchmark scene (q-model, N = 2, 16 float32 columns, one Philox4x32-10 call per 4
parents), exactly, not statistically:

* no local memory at all (a spill or a dynamically indexed row would put it there);
* the emission of a row is one straight-line block: the largest basic block holds every Philox call
  of the row (4 calls x at least 12 wide multiplies) and no float64 arithmetic (the observers
  accumulate in float64, so any observer work inside the emission would show as such);
* two parities, two such blocks; with ``one_body`` a single one, about half the code.

Compiling needs only Warp's bundled NVRTC; if this Warp build lacks it the test is skipped.
"""
import pytest

wp = pytest.importorskip("warp")

import grainstress  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.models.q.warp import kernel as wq  # noqa: E402
from grainstress.testing.ptx import module_ptx  # noqa: E402

W = 16


def _sweep_ptx(monkeypatch, one_body):
    monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", "reg")
    monkeypatch.setattr(wq.QKernel, "reg_one_body", one_body)
    # the benchmark scene (benchmarks/shapes.py bench_scene): histogram of w/<w> at the bottom, nothing else
    kernel = make_kernel(grainstress.Scene.from_dict({
        "name": "ptx", "silo": {"width": W, "height": 8}, "model": {"kind": "q", "legs": 2, "q": {"family": "uniform"}},
        "ensemble": {"realisations": 8, "seed": 1},
        "observe": {"depths": [8], "histogram": {"bins": 64, "u_max": 8.0}, "profile": False},
        "run": {"backend": "warp", "device": "cpu", "precision": "float32"}}))
    assert kernel.spec.scheme == "reg" and kernel.spec.one_body == one_body and kernel.spec.hist
    try:
        ptx = module_ptx(kernel.k.module, 90)
    except Exception as err:  # no NVRTC in this Warp build: nothing to inspect
        pytest.skip(f"Warp cannot compile for sm_90 here: {err}")
    (name,) = [k for k in ptx if "sweep" in k]
    return ptx[name]


def _emission_blocks(blocks):
    """Blocks holding a whole row's Philox calls: W/4 calls of 10 rounds x 2 wide multiplies, of which the
    compiler folds the first round's (its counter words are constants of the unrolled block) and hoists a
    few more out of the row; 15 per call remain at W = 16, so >= 12 per call marks an emission block."""
    return [b for _, b in blocks if b.count("mul.wide.u32") >= 12 * (W // 4)]


@pytest.mark.parametrize("one_body", [False, True])
def test_reg_row_is_straight_line_in_registers_without_observers(monkeypatch, one_body):
    ops, blocks = _sweep_ptx(monkeypatch, one_body)
    assert not [op for op in ops if ".local" in op]                      # nothing spilled
    rows = _emission_blocks(blocks)
    assert len(rows) == (1 if one_body else 2)                           # one block per row body
    for b in rows:
        f64 = [op for op in b if "f64" in op and op.split(".")[0] in ("add", "sub", "mul", "div", "fma", "cvt")]
        assert not f64, f"float64 (observer) arithmetic inside the emission: {f64[:4]}"
        assert not [op for op in b if op.startswith("bra")][:-1]         # at most the block's closing branch


def test_one_body_halves_the_emission_code(monkeypatch):
    two = sum(len(b) for b in _emission_blocks(_sweep_ptx(monkeypatch, False)[1]))
    one = sum(len(b) for b in _emission_blocks(_sweep_ptx(monkeypatch, True)[1]))
    # one body: the same Philox and split per site plus two selects per child (W of them)
    assert one <= 0.5 * two + 4 * W, (one, two)
