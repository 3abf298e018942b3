"""What one grain costs in GPU instructions, without a GPU: ``python -m benchmarks.sass_budget``.

The rate targets of the 2+1-D q-model (issue 15) and the rooflines of issue 19 are bounded by instruction
issue, not by DRAM, once the random numbers are drawn per grain: an H100 SXM issues at most 132 SMs × 4
schedulers × 32 lanes × 1.98 GHz = 3.35e13 thread-instructions/s, so a rate R site-updates/s leaves 3.35e13/R
instructions per grain at perfect issue.  This script compiles small Warp kernels for sm_90
(``wp.compile_aot_module(..., use_ptx=True)``: Warp's NVRTC, no driver needed), assembles them with ``ptxas``
and counts their SASS with ``cuobjdump`` (:func:`benchmarks.taichi_gap.sass_mix`), and prints

* the SASS instructions of one Philox4x32 call of :func:`grainstress.backends.warp.philox.loader`, for 10 and 7
  rounds: the difference between kernels making 8 and 4 calls a thread, divided by 4 (so the fixed cost of a
  kernel cancels);
* the static size of the 2+1-D q-model's row kernels per q family (``--q3d``), the benchmark scene of
  :mod:`benchmarks.q3d_probe`, with their registers;
* the same for the 2+1-D tensorial model's kernels (``--t3d``, :func:`benchmarks.tensorial3d.tensorial3d_scene`),
  with their global loads (each costs Warp's array indexing, ~9 integer instructions).

Needs ``ptxas`` and ``cuobjdump`` on the PATH (CUDA toolkit, or the ``nvidia-cuda-cuobjdump`` wheel).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from .taichi_gap import module_sass


def philox_calls(calls: int, rng: str, arch: int, tmp: Path) -> int:
    """SASS instructions of a kernel whose thread makes ``calls`` Philox calls (xor of their words stored)."""
    import warp as wp

    from grainstress.backends.warp import philox

    load = philox.loader(1, rng)
    name = f"sass_budget_{calls}_{rng.replace('-', '_')}"
    wp.set_module_options({"fuse_fp": False, "enable_backward": False}, module=name)

    @wp.kernel(module=name)
    def k(out: wp.array(dtype=wp.uint32), seed: wp.uint32):
        i = wp.tid()
        acc = wp.uint32(0)
        for c in range(wp.static(calls)):
            m = load(seed, wp.uint32(i), i * wp.static(calls) + c, 7, 3)
            acc = acc ^ m[0, 0] ^ m[0, 1] ^ m[0, 2] ^ m[0, 3]
        out[i] = acc

    (row,) = module_sass(name, arch, tmp / name).values()
    return row["instructions"]


def q3d_kernels(arch: int, tmp: Path) -> list[tuple]:
    """(family, precision, kernel, registers, SASS instructions) of the q3d benchmark scene's row kernels."""
    from grainstress.models.registry import make_kernel

    from .q3d_probe import FAMILIES, scene

    out = []
    for fam in ("fixed", "binary", "uniform", "spacings"):
        for precision in ("float32", "float64"):
            k = make_kernel(scene(64, 1024, 8, precision, "cpu", FAMILIES[fam]))
            for name, row in module_sass(k.k.module, arch, tmp / f"q3d_{fam}_{precision}").items():
                if "_row_" in name:
                    out.append((fam, precision, name.split("__")[0].strip("_"), row.get("registers"),
                                row.get("instructions")))
    return out


def t3d_kernels(arch: int, tmp: Path) -> list[tuple]:
    """(precision, kernel, registers, SASS instructions, global loads) of the tensorial3d benchmark scene."""
    from grainstress.models.registry import make_kernel

    from .tensorial3d import tensorial3d_scene

    out = []
    for precision in ("float32", "float64"):
        k = make_kernel(tensorial3d_scene(8, 256, 8, precision, "warp", "cpu"))
        for name, row in module_sass(k.k.module, arch, tmp / f"t3d_{precision}").items():
            out.append((precision, name.split("__locals__")[-1].split("_cuda")[0], row.get("registers"),
                        row.get("instructions"), (row.get("mix") or {}).get("LDG", 0)))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.sass_budget", description=__doc__.splitlines()[0])
    ap.add_argument("--arch", type=int, default=90)
    ap.add_argument("--q3d", action="store_true", help="also the 2+1-D q-model's row kernels")
    ap.add_argument("--t3d", action="store_true", help="also the 2+1-D tensorial model's kernels")
    a = ap.parse_args(argv)
    import warp as wp

    wp.config.quiet = True
    wp.init()
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        for rng in ("philox4x32-10", "philox4x32-7"):
            n4, n8 = philox_calls(4, rng, a.arch, tmp), philox_calls(8, rng, a.arch, tmp)
            print(f"{rng}: {(n8 - n4) / 4:.1f} SASS instructions per call (4 words)")
        if a.q3d:
            print("| q | precision | kernel | registers | SASS instructions |")
            print("| --- | --- | --- | --- | --- |")
            for fam, precision, name, regs, n in q3d_kernels(a.arch, tmp):
                print(f"| {fam} | {precision} | {name} | {regs} | {n} |")
        if a.t3d:
            print("| precision | kernel | registers | SASS instructions | LDG |")
            print("| --- | --- | --- | --- | --- |")
            for precision, name, regs, n, ldg in t3d_kernels(a.arch, tmp):
                print(f"| {precision} | {name} | {regs} | {n} | {ldg} |")


if __name__ == "__main__":
    main()
