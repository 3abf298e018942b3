"""What a Warp kernel compiles to on the GPU, without a GPU: ``python -m benchmarks.ptx [options]``.

Builds the benchmark scene's Warp kernels on the CPU (benchmarks/shapes.py), compiles their module
for sm_90 with ``wp.compile_aot_module(..., use_ptx=True)`` (Warp's bundled NVRTC needs no driver)
and prints, per kernel: the PTX instruction count, the instruction mix, local-memory accesses (a
register spill or a dynamically indexed vector) and the largest straight-line blocks (basic blocks
between labels).  PTX is not SASS (ptxas still allocates registers and schedules), but branches,
local memory and code size show up here already: that is how the REG observer change was checked
(benchmarks/RESULTS.md, section 1, third session).

    python -m benchmarks.ptx --scheme reg --width 32 --precision float32
    python -m benchmarks.ptx --scheme reg --width 32 --one-body
    python -m benchmarks.ptx --model tensorial --width 32
    python -m benchmarks.ptx --effect "profile at every depth"     # a row of benchmarks/effects.py
    python -m benchmarks.ptx --reduce                              # the granule reductions (backends/warp/reduce.py)
"""
from __future__ import annotations

import argparse
import collections
import os


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.ptx")
    ap.add_argument("--model", choices=["q", "tensorial"], default="q")
    ap.add_argument("--scheme", default="", help="GRAINSTRESS_WARP_SCHEME (sweep | reg | rows | tile); default auto")
    ap.add_argument("--width", type=int, default=32)
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--rng", default="philox4x32-10")
    ap.add_argument("--q", default="uniform", help="q family (fixed: no random draw)")
    ap.add_argument("--one-body", action="store_true", help="REG with one row body (QKernel.reg_one_body)")
    ap.add_argument("--arch", type=int, default=90)
    ap.add_argument("--blocks", type=int, default=4, help="largest straight-line blocks to list per kernel")
    ap.add_argument("--effect", default="", help="the benchmark scene with this effect (benchmarks/effects.py EFFECTS)")
    ap.add_argument("--reduce", action="store_true", help="the granule reduction kernels instead of a scene's")
    a = ap.parse_args(argv)
    if a.scheme:
        os.environ["GRAINSTRESS_WARP_SCHEME"] = a.scheme
    import warp as wp

    wp.config.quiet = True
    wp.init()
    from grainstress.models.registry import make_kernel
    from grainstress.models.q.warp.kernel import QKernel
    from grainstress.testing.ptx import module_ptx

    from .shapes import bench_scene, tensorial_scene

    QKernel.reg_one_body = a.one_body
    if a.reduce:
        from grainstress.backends.warp import reduce
        module = reduce.__name__
    else:
        if a.effect:
            from .effects import EFFECTS, _scene
            sc = _scene(64, a.width, 64, a.precision, "warp", "cpu", EFFECTS[a.effect])
        elif a.model == "q":
            sc = bench_scene(64, a.width, 64, a.precision, "warp", "cpu", q=a.q, rng=a.rng)
        else:
            sc = tensorial_scene(64, a.width, 64, a.precision, "warp", "cpu")
        kernel = make_kernel(sc)
        module = kernel.k.module
        print(f"spec: {kernel.spec}")
    for name, (ops, blocks) in module_ptx(module, a.arch).items():
        mix = collections.Counter(ops)
        local = sum(v for k, v in mix.items() if ".local" in k)
        f64 = sum(v for k, v in mix.items() if "f64" in k)
        print(f"\n{name}: {len(ops)} instructions, {len(blocks)} basic blocks, {local} local-memory accesses, "
              f"{f64} float64 instructions, {sum(v for k, v in mix.items() if k.startswith('ld.global'))} global loads")
        print("  mix: " + ", ".join(f"{k} {v}" for k, v in mix.most_common(12)))
        for label, b in sorted(blocks, key=lambda x: -len(x[1]))[:a.blocks]:
            c = collections.Counter(b)
            print(f"  block {label}: {len(b)} instructions ({', '.join(f'{k} {v}' for k, v in c.most_common(6))})")


if __name__ == "__main__":
    main()
