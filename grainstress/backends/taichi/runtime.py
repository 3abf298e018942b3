"""The Taichi runtime: initialised once per process, lazily, on one architecture.

Policy.  Taichi keeps one global runtime; ``ti.init`` on another arch tears
down every field, ndarray and compiled kernel of the process, so switching
arch is not cheap and would silently invalidate live kernels.  grainstress
therefore:

* initialises Taichi lazily, on the first :func:`ensure` (importing this
  package initialises nothing, so a Dask client never starts CUDA);
* accepts any later request for the same device;
* refuses a request for a *different* device with a clear error (run the
  other device in another process, e.g. another Dask worker).

Options: ``fast_math=False`` (IEEE arithmetic without contraction or
reassociation, so the kernels round exactly like the NumPy reference);
``default_fp=f64`` (an untyped literal inside a bound formula keeps full
precision before ``real(...)`` rounds it once, like NumPy's
``np.float32(python_float)``); ``default_ip=i32``.  Taichi silently falls
back to the CPU when CUDA cannot start; :func:`ensure` detects that and
raises instead.

``GRAINSTRESS_TAICHI_ASM=1`` (for profiling, :mod:`benchmarks.taichi_gap`): Taichi writes each kernel's
generated assembly (PTX on CUDA) to the working directory, with the offline cache off so that every
kernel is compiled in the process.
"""
from __future__ import annotations

import os

# Quiet unless asked: the CLI shows a progress bar on a terminal and nothing otherwise, so
# Taichi's import banner and "Starting on arch" line stay off (GRAINSTRESS_TAICHI_VERBOSE=1 keeps them).
_VERBOSE = bool(os.environ.get("GRAINSTRESS_TAICHI_VERBOSE"))
if not _VERBOSE:
    os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "false")

import taichi as ti  # noqa: E402

_ARCH: dict[str, str] = {}  # {"device": "cpu" | "cuda"} once initialised
DEVICES = ("cpu", "cuda")


def version() -> str:
    """Taichi's version as a string, e.g. '1.7.4'."""
    v = ti.__version__
    return ".".join(str(x) for x in v) if isinstance(v, tuple) else str(v)


def ensure(device: str) -> str:
    """Initialise Taichi on ``device`` ('cpu' or 'cuda') unless already done; returns it."""
    if device not in DEVICES:
        raise ValueError(f"run.device: the taichi backend runs on 'cpu' or 'cuda', got {device!r}")
    current = _ARCH.get("device")
    if current == device:
        return device
    if current is not None:
        raise RuntimeError(
            f"the Taichi runtime of this process is already initialised for {current!r}; it cannot "
            f"switch to {device!r} (ti.init would destroy every live kernel and field). Run the "
            f"{device!r} scene in a separate process.")
    arch = ti.cuda if device == "cuda" else ti.cpu
    import contextlib
    import io

    from grainstress.backends.fpenv import kept

    # ti.init prints "[Taichi] Starting on arch=..." unconditionally; keep stdout clean.  It also sets
    # flush-to-zero in this thread: kept() gives the thread IEEE subnormals back (backends/fpenv.py)
    with kept(), contextlib.redirect_stdout(io.StringIO()) if not _VERBOSE else contextlib.nullcontext():
        asm = bool(os.environ.get("GRAINSTRESS_TAICHI_ASM"))
        ti.init(arch=arch, default_fp=ti.f64, default_ip=ti.i32, fast_math=False,
                log_level=ti.WARN, offline_cache=not asm, **({"print_kernel_asm": True} if asm else {}))
    got = ti.lang.impl.current_cfg().arch
    if device == "cuda" and got != ti.cuda:
        _ARCH["device"] = "cpu"  # Taichi fell back to the CPU: that runtime stays usable
        raise RuntimeError("run.device = 'cuda': Taichi could not start CUDA on this machine "
                           f"(it fell back to {got.name}); use run.device = 'cpu'")
    _ARCH["device"] = device
    return device


def current() -> str | None:
    """The device the runtime was initialised for, or None before the first :func:`ensure`."""
    return _ARCH.get("device")


def cpu_threads() -> int:
    """Worker threads of Taichi's CPU backend (one per core by default)."""
    return int(ti.lang.impl.current_cfg().cpu_max_num_threads)
