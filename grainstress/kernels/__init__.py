"""Kernels: one subpackage per backend (``numpy``, ``warp``, ``taichi``).

Backends differ in how they launch loops, never in the physics: every
formula comes from :mod:`grainstress.formulae`.  Warp and Taichi are imported
lazily, only when a scene asks for them (so that Dask workers, not the
client, initialise CUDA).
"""
