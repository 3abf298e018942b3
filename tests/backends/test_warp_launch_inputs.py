"""``backends.warp.launch.inputs``: kernel arguments by name, put in the kernel's order; a missing or unknown
name is refused (a reordered or extended signature cannot take a positional list silently)."""
from __future__ import annotations

import numpy as np
import pytest

wp = pytest.importorskip("warp")

from grainstress.backends.warp.launch import inputs, names  # noqa: E402


def test_names_in_signature_order_and_the_launch_they_make():
    from tests.backends.warp_launch_kernel import axpy

    wp.init()
    assert names(axpy) == ["y", "x", "a", "shift"]
    y = wp.array(np.ones(4, np.float32), device="cpu")
    x = wp.array(np.arange(4, dtype=np.float32), device="cpu")
    args = inputs(axpy, shift=1, a=2.0, x=x, y=y)          # any keyword order
    assert args[2:] == [2.0, 1]
    wp.launch(axpy, dim=4, inputs=args, device="cpu")
    np.testing.assert_array_equal(y.numpy(), 1.0 + 2.0 * np.roll(np.arange(4), -1))   # exact: small integers


@pytest.mark.parametrize("named, words", [({"y": 0, "x": 0, "a": 1.0}, "missing arguments ['shift']"),
                                          ({"y": 0, "x": 0, "a": 1.0, "shift": 0, "b": 2}, "unknown arguments ['b']"),
                                          ({"y": 0, "x": 0, "alpha": 1.0, "shift": 0}, "unknown arguments ['alpha']")])
def test_missing_or_unknown_names_are_refused(named, words):
    from tests.backends.warp_launch_kernel import axpy

    with pytest.raises(TypeError) as err:
        inputs(axpy, **named)
    assert words in str(err.value) and "axpy" in str(err.value)
