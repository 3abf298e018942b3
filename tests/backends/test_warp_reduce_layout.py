"""The per-granule reductions of the Warp kernels read memory the way a GPU wants (backends/warp/reduce.py).

The per-row sums of a chunk are stored [row][slot][realisation]; a reduction thread sums the 32
realisations of one granule of one row.  On the H100 the profile, the response centroid and the
outflow (the observers with per-row sums) cost 12-23x the histogram-only kernel, in proportion to
the values the reductions read (1 : 2 : 2), while on the CPU they cost 1.6-2x.  The reductions
put the row index last (fastest-varying thread index), so the 32 threads of a warp read addresses
n_row·batch·8 bytes apart (4 MiB, a power of two, at 262144 realisations).  Checked here, exactly:

* every reduction launch has the granule axis last (neighbouring threads, neighbouring granules:
  one warp load spans 8 KiB), for each scene with per-row or per-depth sums, q-model and tensorial;
* the paired two-pass kernel (centroid and its square, outflow left and right, in one launch that
  reads the sums once) keeps its granule in registers: no local memory in its PTX for sm_90, and
  2·GRANULE global loads (each value read once, not four times);
* the outputs of a batch are host copies: the next batch (which reuses the device buffers) leaves
  them as they were.

The values themselves (same summation order as before: the same bits) are the equivalence tests'.
"""
import collections
import os

import numpy as np
import pytest

wp = pytest.importorskip("warp")

import grainstress  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.backends.warp import reduce  # noqa: E402
from grainstress.models.tensorial.warp import reduce as tensorial_reduce
from grainstress.observables.granules import n_granules  # noqa: E402
from grainstress.observables.moments import GRANULE  # noqa: E402
from grainstress.testing.ptx import module_ptx  # noqa: E402

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")   # as the equivalence tests

B, W, H = 100, 16, 12   # 4 granules (the last short), 11 rows below the top: G differs from every row count

OBSERVE = {
    "profile": {"profile": True},
    "response": {"profile": False, "response": {"samples": 0}},
    "outflow": {"profile": False, "outflow": True},
    "correlation": {"profile": False, "correlation": {"max_lag": 4}},
    "pressure": {"profile": False, "pressure": True},
}


def _scene(model: str, observe: dict, boundary: str = "periodic"):
    obs = {"depths": [6, H], "histogram": {"bins": 16, "u_max": 4.0}}
    obs.update(observe)
    return grainstress.Scene.from_dict({
        "name": "layout", "silo": {"width": W, "height": H, "boundary": boundary},
        "model": ({"kind": "q", "legs": 2} if model == "q" else
                  {"kind": "random_symmetric", "c0": 0.5, "sigma": 0.2, "tan_psi": 1.0}),
        "ensemble": {"realisations": B, "seed": 3, "batch": B}, "observe": obs,
        "run": {"backend": "warp", "device": DEVICE, "precision": "float32"}})


def _reduction_launches(monkeypatch, scene):
    """[(kernel key, dim)] of every reduction launched by one batch of ``scene``."""
    mine = {id(k) for mod in (reduce, tensorial_reduce) for k in vars(mod).values() if isinstance(k, wp.Kernel)}
    seen, real = [], wp.launch

    def launch(kernel, *args, **kw):
        if id(kernel) in mine:
            dim = kw.get("dim", args[0] if args else None)
            seen.append((kernel.key, tuple(dim) if isinstance(dim, (tuple, list)) else (dim,)))
        return real(kernel, *args, **kw)

    kernel = make_kernel(scene)
    monkeypatch.setattr(wp, "launch", launch)
    kernel.run_batch(0, B)
    return seen


@pytest.mark.parametrize("model", ["q", "tensorial"])
@pytest.mark.parametrize("what", sorted(OBSERVE))
def test_reductions_put_the_granule_index_last(monkeypatch, model, what):
    boundary = "open" if what == "outflow" else "periodic"
    seen = _reduction_launches(monkeypatch, _scene(model, OBSERVE[what], boundary))
    granule_launches = [(k, d) for k, d in seen if k != "fold"]
    assert granule_launches, "no reduction launched"
    G = n_granules(B)
    wrong = [(k, d) for k, d in granule_launches if d[-1] != G]
    assert not wrong, f"granule axis ({G}) not last: {wrong}"
    counts = collections.Counter(k for k, _ in granule_launches)
    # the centroid pair and the outflow sides are one launch per chunk, not two
    assert "twopass4" not in counts, counts


def test_paired_two_pass_reduction_keeps_the_granule_in_registers():
    try:
        ptx = module_ptx(reduce.__name__, 90)
    except Exception as err:  # no NVRTC in this Warp build: nothing to inspect
        pytest.skip(f"Warp cannot compile for sm_90 here: {err}")
    (name,) = [k for k in ptx if k.startswith("twopass4x2")]
    ops, _ = ptx[name]
    assert not [op for op in ops if ".local" in op]
    assert sum(op.startswith("ld.global") for op in ops) == 2 * GRANULE


def test_batch_outputs_are_host_copies():
    kernel = make_kernel(_scene("q", OBSERVE["response"]))
    first = kernel.run_batch(0, B)
    keep = {k: (np.array(v.mean), np.array(v.m2)) for k, v in first.granules.items() if hasattr(v, "m2")}
    kernel.run_batch(B, 2 * B)   # other realisations: every device buffer is overwritten
    for k, (mean, m2) in keep.items():
        np.testing.assert_array_equal(first.granules[k].mean, mean, err_msg=k)
        np.testing.assert_array_equal(first.granules[k].m2, m2, err_msg=k)
