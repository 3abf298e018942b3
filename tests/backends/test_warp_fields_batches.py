"""A Warp batch that stores no field runs the kernels compiled without fields, with the same bits.

Full fields are kept for the first ``MAX_FIELDS`` realisations only (backends/contract.py), so every later
batch has nothing to store; its kernels are then those of the spec without ``fields`` (promise 3: an absent
effect costs nothing), which neither observe every row for the fields nor hold their buffer.  Exact: the
fields change no observer slot, so the same batch run by the kernels with fields (forced here) gives every
summary bit for bit, for the q-model (TILE and REG schemes) and a tensorial model.
"""
import os

import numpy as np
import pytest

wp = pytest.importorskip("warp")

from grainstress.backends.contract import MAX_FIELDS  # noqa: E402
from grainstress.models.registry import make_kernel  # noqa: E402
from grainstress.observables.moments import Moments  # noqa: E402
from grainstress.scene import Scene  # noqa: E402

DEVICE = os.environ.get("GRAINSTRESS_WARP_TEST_DEVICE", "cpu")


def scene(model, width, scheme):
    return Scene.model_validate({
        "silo": {"width": width, "height": 10, "boundary": "open"}, "model": model,
        "ensemble": {"realisations": MAX_FIELDS + 32, "seed": 3, "batch": 32},
        "observe": {"depths": [5, 10], "histogram": {"bins": 8, "u_max": 4.0}, "profile": False, "fields": True,
                    "outflow": True},
        "run": {"backend": "warp", "device": DEVICE, "precision": "float64"}}), scheme


CASES = [scene({"kind": "q", "legs": 2, "q": {"family": "uniform"}}, 64, "tile"),
         scene({"kind": "q", "legs": 3, "q": {"family": "uniform"}}, 12, "reg"),
         scene({"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": 0.6}}, 16, "sweep")]


def same_granules(a, b):
    assert sorted(a) == sorted(b)
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, Moments):
            for f in ("n", "mean", "m2"):
                np.testing.assert_array_equal(getattr(x, f), getattr(y, f), err_msg=f"{key}.{f}")
        else:
            np.testing.assert_array_equal(x, y, err_msg=key)


@pytest.mark.parametrize("sc, scheme", CASES, ids=["q-tile", "q-reg", "three-leg-sweep"])
def test_batches_past_the_fields_run_without_them_and_give_the_same_bits(sc, scheme, monkeypatch):
    monkeypatch.setenv("GRAINSTRESS_WARP_SCHEME", scheme)
    k = make_kernel(sc)
    assert k.spec.scheme == scheme and k.spec.fields
    first = k.run_batch(0, 32)
    assert k.k is k._k_fields and len(first.fields) == 32
    late = k.run_batch(MAX_FIELDS, MAX_FIELDS + 32)
    assert k.k is k._k_plain and not k.k.spec.fields and late.fields == {}
    forced = make_kernel(sc)
    forced._batch_kernels = lambda nf: forced._k_fields
    again = forced.run_batch(MAX_FIELDS, MAX_FIELDS + 32)
    assert forced.k.spec.fields and again.fields == {}
    same_granules(late.granules, again.granules)
    assert late.rng_calls == again.rng_calls
