"""Named kernel arguments for ``wp.launch``.

``wp.launch`` takes a kernel's inputs as one positional list, which must match the kernel's signature by
position: a list of 15-20 arrays and numbers, several of the same type, would take a reordered or
extended signature silently.  :func:`inputs` builds that list from keyword arguments named as the
kernel's own parameters and refuses a missing or unknown name.  The kernel and its generated code are
unchanged (a Warp struct argument would change the code the compiler emits for the hot loops).
"""
from __future__ import annotations


def names(kernel) -> list[str]:
    """The parameter names of a Warp kernel, in signature order."""
    return [a.label for a in kernel.adj.args]


_ORDER: dict = {}      # kernel -> its parameter names (kernels live as long as the process)


def inputs(kernel, **named) -> list:
    """The positional ``inputs`` of ``wp.launch(kernel, ...)`` from its arguments given by name.

    Called on every launch (per row in the row-stepped kernels), so the names are looked up once per
    kernel and the good case is one list comprehension: as many names as parameters, each of them found.
    """
    order = _ORDER.get(kernel)
    if order is None:
        order = _ORDER[kernel] = tuple(names(kernel))
    if len(named) == len(order):
        try:
            return [named[n] for n in order]
        except KeyError:
            pass
    missing = [n for n in order if n not in named]
    unknown = [n for n in named if n not in order]
    if missing or unknown:
        raise TypeError(f"kernel {kernel.key}: missing arguments {missing}, unknown arguments {unknown}")
    return [named[n] for n in order]
