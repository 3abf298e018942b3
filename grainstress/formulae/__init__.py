"""Physics and RNG formulae, each written once as plain Python.

The functions here use only arithmetic, comparisons and a small set of free
names (``u32``, ``u64``, ``real``, ``log``, ``exp``, ``floor_int``,
``select``, ``minimum``).  Each backend binds those names to its own
primitives with :func:`grainstress.formulae.bind.bind`: NumPy ufuncs for the
reference backend, ``wp.*`` inside ``@wp.func`` for Warp, ``ti.*`` inside
``@ti.func`` for Taichi.  Backends therefore differ only in how they launch
loops, never in the physics (habit 1 of ``shared/style/EXAMPLES.md``).
"""
