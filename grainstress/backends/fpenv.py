"""The calling thread's floating-point environment, kept across a library call that changes it.

``ti.init`` (Taichi's CPU backend) leaves the main thread with flush-to-zero / denormals-are-zero set.
Everything that thread computes afterwards, NumPy reference kernels and Warp CPU kernels included,
then rounds subnormal results to zero: a NumPy run's bits would depend on whether Taichi had been
initialised earlier in the process (measured: 14 sites of a 4096-column response at depth 1100 became
0).  :func:`kept` restores the environment saved before such a call (C99 ``fegetenv``/``fesetenv``
through ctypes; a platform without them keeps whatever the call left).  Taichi's own kernels are not
affected: they keep flushing subnormals, as they did.
"""
from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
from functools import lru_cache


@lru_cache(maxsize=1)
def _libm():
    for name in (ctypes.util.find_library("m"), "libm.so.6", ctypes.util.find_library("c")):
        if not name:
            continue
        try:
            lib = ctypes.CDLL(name)
            lib.fegetenv, lib.fesetenv   # noqa: B018 - both must exist
            return lib
        except (OSError, AttributeError):
            continue
    return None


@contextlib.contextmanager
def kept():
    """Run the ``with`` body, then put back the floating-point environment the thread had before it."""
    lib = _libm()
    env = ctypes.create_string_buffer(256)          # larger than any platform's fenv_t
    saved = lib is not None and lib.fegetenv(env) == 0
    try:
        yield
    finally:
        if saved:
            lib.fesetenv(env)
