"""Re-bind the formulae's free names to one backend's primitives.

>>> import numpy as np
>>> from grainstress.formulae import philox
>>> ns = {"u32": lambda x: np.asarray(x).astype(np.uint32),
...       "u64": lambda x: np.asarray(x).astype(np.uint64),
...       "lo32": lambda p, a, b: np.asarray(p).astype(np.uint32)}
>>> f = bind_modules([philox], ns)
>>> [hex(int(v)) for v in f.mulhilo(np.uint32(0xD2511F53), np.uint32(0xFFFFFFFF))]
['0xd2511f52', '0x2daee0ad']
"""
from __future__ import annotations

import inspect
import types
from typing import Any, Callable, Iterable


def bind_modules(modules: Iterable[types.ModuleType], namespace: dict[str, Any],
                 wrap: Callable[[Callable], Any] = lambda f: f,
                 annotate: Any = None) -> types.SimpleNamespace:
    """Copies of every function of ``modules``, sharing one globals dict.

    The globals are the modules' own, overlaid with ``namespace`` (the backend's
    primitives) and with the wrapped copies themselves, so that a formula that
    calls another formula calls the backend's version of it.  Each copy keeps
    its code object, so ``inspect.getsource`` still finds the source: Warp and
    Taichi parse it and resolve free names through the copy's ``__globals__``.

    ``wrap`` is the backend's decorator (``wp.func``, ``ti.func`` or identity);
    ``annotate``, when given, annotates every argument (``typing.Any`` makes a
    generic ``wp.func``).
    """
    modules = list(modules)
    glb: dict[str, Any] = {}
    for m in modules:
        glb.update(vars(m))
    glb.update(namespace)
    funcs = {}
    for m in modules:
        for name, f in vars(m).items():
            if inspect.isfunction(f) and f.__module__ == m.__name__:
                funcs[name] = _copy(f, glb, annotate)
    bound = {name: wrap(f) for name, f in funcs.items()}
    glb.update(bound)
    return types.SimpleNamespace(**bound)


def _copy(func: Callable, glb: dict, annotate: Any) -> Callable:
    new = types.FunctionType(func.__code__, glb, func.__name__, func.__defaults__, func.__closure__)
    new.__qualname__ = func.__qualname__
    new.__module__ = func.__module__
    new.__doc__ = func.__doc__
    if annotate is not None:
        code = func.__code__
        new.__annotations__ = {n: annotate for n in code.co_varnames[: code.co_argcount]}
    return new
