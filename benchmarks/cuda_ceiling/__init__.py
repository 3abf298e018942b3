"""The hand-written CUDA C++ ceiling of the q-model's REG scheme (issue 19): ``qreg.cu``, built at run time.

* :func:`build` compiles ``qreg.cu`` with nvcc into a shared library (kernel + host entry points), or
  with a host C++ compiler only (``host=True``: the same per-realisation code, no CUDA) for the CPU check;
* :func:`host_run`, :func:`gpu_run`: ctypes wrappers (histogram counts of the bottom row, the final state);
* :func:`reference`: grainstress's NumPy reference kernel on the same scene (the bench scene of
  ``benchmarks/shapes.py``: N = 2, uniform q, periodic, histogram of w/<w> at the bottom, 64 bins on [0, 8)).

``python -m benchmarks.cuda_ceiling`` (``__main__.py``) checks the build against NumPy and times it beside
Warp's REG kernel in the same process; ``python -m benchmarks.cuda_ceiling --host-check`` is the CPU check.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("qreg.cu")
BINS, U_MAX, SEED, WG = 64, 8.0, 1, 1.0      # the bench scene's histogram, seed and grain weight
BPU = BINS / U_MAX


def build(host: bool = False, arch: str = "sm_90", out_dir: str | None = None) -> ctypes.CDLL:
    """Compile qreg.cu (nvcc -arch=ARCH, or g++/c++ -x c++ with ``host``) into a shared library and load it.
    The library is cached by the hash of the source and the command in ``out_dir`` (default: a temp dir)."""
    src = SOURCE.read_bytes()
    if host:
        cxx = os.environ.get("CXX") or shutil.which("g++") or shutil.which("c++") or shutil.which("clang++")
        if not cxx:
            raise RuntimeError("no host C++ compiler (g++, c++, clang++)")
        cmd = [cxx, "-O2", "-ffp-contract=off", "-shared", "-fPIC", "-x", "c++", str(SOURCE)]
    else:
        nvcc = shutil.which("nvcc") or ("/usr/local/cuda/bin/nvcc" if Path("/usr/local/cuda/bin/nvcc").exists() else None)
        if not nvcc:
            raise RuntimeError("nvcc not found")
        cmd = [nvcc, "-O3", f"-arch={arch}", "-shared", "-Xcompiler", "-fPIC", "-Xcompiler", "-ffp-contract=off",
               str(SOURCE)]
    tag = hashlib.sha1(src + " ".join(cmd[1:]).encode()).hexdigest()[:12]
    out = Path(out_dir or Path(tempfile.gettempdir()) / "grainstress-cuda-ceiling")
    out.mkdir(parents=True, exist_ok=True)
    lib = out / f"qreg-{'host' if host else arch}-{tag}.so"
    if not lib.exists():
        tmp = lib.with_suffix(f".{os.getpid()}.tmp")
        subprocess.run(cmd + ["-o", str(tmp)], check=True)
        tmp.replace(lib)
    dll = ctypes.CDLL(str(lib))
    i64p, u32p = ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_uint32)
    dll.qc_host_philox.argtypes = [u32p, ctypes.c_uint32, ctypes.c_uint32, u32p]
    dll.qc_host_run.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_int64,
                                ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int,
                                i64p, ctypes.c_void_p]
    if not host:
        dll.qc_gpu_run.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_int,
                                   ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_int,
                                   ctypes.c_int, ctypes.c_int, i64p, ctypes.POINTER(ctypes.c_double), ctypes.c_void_p]
        dll.qc_gpu_error.restype = ctypes.c_char_p
        dll.qc_gpu_regs.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int]
    dll.path = str(lib)
    return dll


def _real(precision):
    return np.float64 if precision == "float64" else np.float32


def host_philox(dll, c, k0, k1) -> np.ndarray:
    c = np.ascontiguousarray(c, dtype=np.uint32)
    out = np.zeros(4, dtype=np.uint32)
    dll.qc_host_philox(c.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)), k0, k1,
                       out.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)))
    return out


def host_run(dll, precision, width, r0, n, rows, seed=SEED):
    """(counts (BINS + 2,), state (n, width)) of realisations r0..r0+n-1 from the host build of the scheme."""
    counts = np.zeros(BINS + 2, dtype=np.int64)
    state = np.zeros((n, width), dtype=_real(precision))
    rc = dll.qc_host_run(int(precision == "float64"), width, seed, r0, n, rows, WG, rows * WG, BPU, BINS,
                         counts.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), state.ctypes.data)
    if rc:
        raise ValueError(f"qc_host_run: width {width} not compiled")
    return counts, state


def gpu_run(dll, precision, width, n, rows, repeat=3, rounds=10, state=False, seed=SEED, minb=1):
    """(counts, times (repeat,), state or None) of realisations 0..n-1 on the GPU; ``minb``: the kernel
    compiled for at least that many blocks of 256 threads per SM (1, or 2 with 10 rounds: <= 128 registers)."""
    counts = np.zeros(BINS + 2, dtype=np.int64)
    times = np.zeros(max(repeat, 0), dtype=np.float64)
    st = np.zeros((n, width), dtype=_real(precision)) if state else None
    rc = dll.qc_gpu_run(int(precision == "float64"), width, seed, n, rows, WG, rows * WG, BPU, BINS, repeat, rounds, minb,
                        counts.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                        times.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), st.ctypes.data if state else None)
    if rc:
        raise RuntimeError(f"qc_gpu_run: {dll.qc_gpu_error().decode()}")
    return counts, times, st


def gpu_regs(dll, precision, width, rounds=10, minb=1):
    """(registers per thread, local bytes) of the kernel, from cudaFuncGetAttributes."""
    v = dll.qc_gpu_regs(int(precision == "float64"), width, rounds, minb)
    return (v // 1000, v % 1000) if v >= 0 else (None, None)


def reference(precision, width, n, rows, seed=SEED):
    """(counts (BINS + 2,), state (n, width)) from grainstress's NumPy reference (``models/q/numpy.py``):
    the histogram counts of ``run_batch`` summed over granules, and the last row from the kernel's own
    top/fractions/split/emit, the loop of ``run_batch``."""
    from grainstress.models.registry import make_kernel

    from ..shapes import bench_scene

    scene = bench_scene(n, width, rows, precision, "numpy", "cpu")
    scene = scene.replace(**{"ensemble.seed": seed})
    k = make_kernel(scene)
    res = k.run_batch(0, n)
    counts = sum(np.asarray(g["hist_counts"]) for g in res.granules).reshape(-1, BINS + 2).sum(axis=0)
    rs = np.arange(0, n, dtype=np.int64)
    w, _ = k.top(rs)
    for t in range(rows - 1):
        w, _ = k.emit(k.split(k.fractions(rs, t), w), t, k.body(t + 1))
    return counts.astype(np.int64), w


def reference_philox(c, k0, k1) -> np.ndarray:
    """grainstress's Philox4x32-10 (formulae/philox.py bound to NumPy) of one counter and key."""
    from grainstress.backends.numpy.prims import PHILOX

    a = [np.array([x], dtype=np.uint32) for x in (*c, k0, k1)]
    return np.array([int(x[0]) for x in PHILOX["philox4x32-10"](*a)], dtype=np.uint32)


def check(dll, run, label, cases=(("float64", 32, 64, 48), ("float32", 32, 64, 48), ("float64", 64, 33, 17),
                                  ("float32", 64, 40, 21), ("float32", 16, 64, 9))) -> list[str]:
    """Compare ``run(precision, width, n, rows) -> (counts, state)`` against the NumPy reference on tiny
    shapes; returns one line per case, raises AssertionError on the first mismatch."""
    lines = []
    for precision, width, n, rows in cases:
        rc, rw = reference(precision, width, n, rows)
        cc, cw = run(precision, width, n, rows)
        same_counts = np.array_equal(rc, cc)
        same_state = np.array_equal(rw.view(np.uint8), np.ascontiguousarray(cw).view(np.uint8))
        diff = float(np.max(np.abs(rw.astype(np.float64) - cw.astype(np.float64))))
        lines.append(f"{label} {precision} {n} x {width} x {rows}: counts {'same' if same_counts else 'DIFFER'} "
                     f"({int(cc.sum())} sites), state {'same bits' if same_state else f'DIFFERS (max |d| {diff:.3g})'}")
        assert same_counts and same_state, lines[-1]
    return lines
