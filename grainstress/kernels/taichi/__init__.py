"""The Taichi backend of the scalar q-model: CPU (multi-threaded, LLVM) and CUDA.

Entry point: :class:`~.qmodel.QKernel` (``QKernel(plan, device="cpu"|"cuda")``),
registered as backend ``"taichi"``.  It reproduces the NumPy reference
(:mod:`grainstress.kernels.numpy.qmodel`): the same Philox4x32-10 numbers
(one evaluation per K = 4 (float32) or 2 (float64) neighbouring columns),
the formulae of :mod:`grainstress.formulae` inlined as ``ti.func``, the same
IEEE operations in the same order, and per-granule summaries with the same
keys and shapes.  Importing the package initialises nothing.

Kernel designs (chosen per batch by ``QKernel.design_for``; both give the
same bits, so the choice never changes a result):

* ``sweep`` (:mod:`.sweep`, :mod:`.window`): one thread per realisation
  sweeps all its rows inside one launch.  A row is emitted and gathered in a
  single pass with the children's partial sums in registers, so the leg
  amounts never touch memory; the two rows of state of a narrow silo stay
  in L1.  Used on the CPU for every shape except a few very wide silos on a
  many-core host, and on CUDA for many narrow silos.
* ``rows`` (:mod:`.rows`): one launch per row, parallel over (realisation,
  tile of 1024 columns); leg amounts go through memory.  Used when there are
  fewer realisations than a third of the threads (CPU) or too few to fill a
  GPU.

Statistics are deterministic: per-(realisation, row, tile) partial results
are merged per granule in a fixed order (:mod:`.reduce`); only integer
histogram counts use atomics.

Modules, one concern each: :mod:`.runtime` (one ``ti.init`` per process),
:mod:`.prims` (formulae bound to ``ti``), :mod:`.spec` (plan constants),
:mod:`.index` (buffer layout), :mod:`.draws` (Philox blocks), :mod:`.family`
(q families), :mod:`.physics` (top row, emission, gathering, outflow),
:mod:`.window` (the fused row step), :mod:`.observe` (per-tile observers),
:mod:`.reduce` (granule merges), :mod:`.sweep` and :mod:`.rows` (the
designs), :mod:`.buffers`, :mod:`.program` (factories cached on the plan),
:mod:`.host` (design choice and host-side summaries, shared with the
tensorial kernel :mod:`.tensorial`) and :mod:`.qmodel`.
"""
