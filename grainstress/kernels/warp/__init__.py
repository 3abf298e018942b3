"""The NVIDIA Warp backend of the scalar q-model (CPU and CUDA).

Files, one concern each:

* :mod:`.prims` binds the formulae's free names to ``wp`` primitives;
* :mod:`.philox` turns Philox4x32-10 calls into per-column uniforms;
* :mod:`.family` builds each q family's fractions (``QKernel._fractions``);
* :mod:`.spec` is what the compiled kernels are specialised on;
* :mod:`.site` holds the per-site observers; :mod:`.strip` the row emission;
* :mod:`.kernels` the specialised kernels; :mod:`.reduce` the fixed-order
  per-granule reductions; :mod:`.qmodel` the ``QKernel`` that schedules them.

Shared with the tensorial models (``tensorial*``): :mod:`.host` (the
schedulers' set-up, buffers, folds, reductions and result assembly),
:mod:`.specs` (Philox columns, strips, accumulator slots of a spec),
:mod:`.accumulator` (the accumulator's sums and row writer), :mod:`.overload`
(the top row's overload) and :mod:`.corr` (the a(x) kernel).

Warp is imported only when this backend is chosen (see
:mod:`grainstress.kernels.registry`).
"""
