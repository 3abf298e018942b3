"""``python -m benchmarks.cuda_ceiling``: the hand-written CUDA C++ REG kernel (qreg.cu) against Warp's.

GPU run (default): build qreg.cu with nvcc, check it against grainstress's NumPy reference on tiny
shapes (the same histogram counts, the same bits of the last row, float32 and float64), then time it on
the benchmark shapes (narrow32 262144 x 32 x 1024, narrow 131072 x 64 x 1024) beside Warp's kernel
(``backend = "warp"``: auto, and REG forced where the row fits in registers) in the same process with
``benchmarks/shapes.py``'s ``time_kernel``, and check that Warp's histogram counts of the timed batch
equal the ceiling's.  Site-updates/s = silos x columns x rows / wall time; the ceiling's wall time is
one launch (histogram reset, kernel, copy of the counts to the host) by CUDA events, best of --repeat
after a warm-up launch, the faster of the kernel compiled for 1 and for 2 blocks of 256 threads per SM
(``__launch_bounds__``; 2: at most 128 registers); Warp's is ``kernel.run_batch`` (every launch, the per-granule histogram and
moments, their copy to the host), best of --repeat.  Writes ceiling.json and ceiling.md to --out.

``--host-check``: no GPU needed: the host build of the same source (g++ -x c++) against NumPy (Philox
words and the scheme), and, when nvcc is present, the nvcc build's host entry points too.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import BINS, build, check, gpu_regs, gpu_run, host_philox, host_run, reference_philox

PHILOX_CASES = [((0, 0, 0, 0), 0, 0), ((1, 2, 3, 4), 5, 6), ((0xFFFFFFFF, 7, 0, 0), 1, 123456),
                ((3, 1023, 0, 0), 1, 262143)]


def philox_lines(dll, label):
    lines = []
    for c, k0, k1 in PHILOX_CASES:
        a, b = host_philox(dll, c, k0, k1), reference_philox(c, k0, k1)
        assert np.array_equal(a, b), f"{label} philox {c} {k0} {k1}: {a} != {b}"
    # Random123's known answer for counter 0, key 0: 6627e8d5 e169c58d bc57ac4c 9b00dbd8
    assert [f"{x:08x}" for x in host_philox(dll, (0, 0, 0, 0), 0, 0)] == ["6627e8d5", "e169c58d", "bc57ac4c", "9b00dbd8"]
    lines.append(f"{label}: Philox4x32-10 words = grainstress's on {len(PHILOX_CASES)} counters "
                 "(and Random123's known answer)")
    return lines


def host_check(args):
    lines = []
    dll = build(host=True, out_dir=args.build_dir)
    lines += philox_lines(dll, "host build")
    lines += check(dll, lambda p, w, n, h: host_run(dll, p, w, 0, n, h), "host build")
    # realisations r0 > 0: the key is the realisation index, not the thread's
    c1, s1 = host_run(dll, "float64", 32, 0, 64, 32)
    c2, s2 = host_run(dll, "float64", 32, 32, 32, 32)
    assert np.array_equal(s1[32:], s2), "host build: realisation offset"
    lines.append("host build: realisations 32..63 alone = the same rows of 0..63")
    if not args.no_nvcc:
        try:
            t0 = time.perf_counter()
            ndll = build(host=False, arch=args.arch, out_dir=args.build_dir)
            lines.append(f"nvcc -arch={args.arch} build: ok ({time.perf_counter() - t0:.0f} s, {ndll.path})")
            lines += philox_lines(ndll, "nvcc build, host entry")
            lines += check(ndll, lambda p, w, n, h: host_run(ndll, p, w, 0, n, h), "nvcc build, host entry",
                           cases=(("float64", 32, 32, 20), ("float32", 64, 32, 13)))
        except RuntimeError as e:
            lines.append(f"nvcc build skipped: {e}")
    print("\n".join(lines))
    return lines


def warp_rate(shape, precision, scheme, repeat, device="cuda"):
    """(G/s, scheme run, bottom-row histogram counts) of Warp's kernel on the bench scene."""
    from grainstress.observables.moments import stack

    from ..kernels import warp_variant
    from ..shapes import bench_scene, time_kernel

    backend, rng, family = warp_variant("warp" if scheme == "auto" else f"warp[{scheme}]")
    silos, cols, rows = shape
    scene = bench_scene(silos, cols, rows, precision, backend, device, q=family, rng=rng)
    best, kernel = time_kernel(scene, silos, repeat)
    res = kernel.run_batch(0, silos)
    # a list of granule dicts or one stacked dict (granule axis first), as a kernel returns them
    counts = np.asarray(stack(res.granules)["hist_counts"], np.int64).sum(axis=0).reshape(-1, BINS + 2).sum(axis=0)
    return silos * cols * rows / best / 1e9, str(getattr(kernel.spec, "scheme", "?")), counts


def gpu(args):
    from grainstress.models.q.warp.register import fits

    from ..shapes import SHAPES

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    dll = build(host=False, arch=args.arch, out_dir=args.build_dir)
    log = [f"nvcc build {time.perf_counter() - t0:.0f} s: {dll.path}"]
    # correctness on the GPU: tiny shapes against NumPy, counts and the last row's bits
    log += check(dll, lambda p, w, n, h: (lambda c, t, s: (c, s))(*gpu_run(dll, p, w, n, h, repeat=0, state=True)),
                 "cuda")
    log += check(dll, lambda p, w, n, h: (lambda c, t, s: (c, s))(*gpu_run(dll, p, w, n, h, repeat=0, state=True,
                                                                            minb=2)),
                 "cuda, 2 blocks/SM", cases=(("float64", 32, 300, 40), ("float32", 64, 300, 33)))
    print("\n".join(log), flush=True)
    rows = []
    for name in args.shapes.split(","):
        shape = SHAPES["gpu"][name]
        silos, cols, H = shape
        for precision in args.precisions.split(","):
            # the kernel compiled for 1 block of 256 threads per SM (every register it wants) and, with
            # Philox-10, for 2 (at most 128 registers); the ceiling is the faster of the two
            variants = {}
            for minb in ([1, 2] if args.rounds == 10 else [1]):
                counts, times, _ = gpu_run(dll, precision, cols, silos, H, repeat=args.repeat, rounds=args.rounds,
                                           minb=minb)
                regs, local = gpu_regs(dll, precision, cols, args.rounds, minb)
                variants[minb] = {"gs": silos * cols * H / times.min() / 1e9, "times_s": times.tolist(),
                                  "registers": regs, "local_bytes": local, "counts": counts}
            assert all(np.array_equal(v["counts"], variants[1]["counts"]) for v in variants.values())
            best = max(variants, key=lambda m: variants[m]["gs"])
            ceil, regs, local = variants[best]["gs"], variants[best]["registers"], variants[best]["local_bytes"]
            row = {"shape": name, "silos": silos, "columns": cols, "rows": H, "precision": precision,
                   "ceiling_gs": ceil, "ceiling_min_blocks": best, "registers": regs, "local_bytes": local,
                   "rounds": args.rounds,
                   "variants": {str(m): {k: v for k, v in d.items() if k != "counts"} for m, d in variants.items()}}
            schemes = ["auto"] + (["reg"] if fits(precision, cols, False) else [])
            for scheme in schemes if not args.no_warp else []:
                try:
                    gs, ran, wc = warp_rate(shape, precision, scheme, args.repeat)
                except Exception as e:   # noqa: BLE001 - a row, not the run
                    row[f"warp_{scheme}_error"] = repr(e)
                    continue
                row[f"warp_{scheme}_gs"], row[f"warp_{scheme}_scheme"] = gs, ran
                row[f"warp_{scheme}_ratio"] = gs / ceil
                row[f"warp_{scheme}_same_counts"] = bool(np.array_equal(wc, counts)) if args.rounds == 10 else None
            rows.append(row)
            print(f"{name} {precision}: ceiling {ceil:.0f} G/s ({regs} registers, {local} B local; " +
                  ", ".join(f"{m} block(s)/SM {d['gs']:.0f} G/s, {d['registers']} regs" for m, d in variants.items())
                  + ")" +
                  "".join(f", warp[{s}] {row[f'warp_{s}_gs']:.0f} G/s ({row[f'warp_{s}_scheme']}, "
                          f"{row[f'warp_{s}_ratio']:.2f}x, counts {'same' if row[f'warp_{s}_same_counts'] else 'DIFFER'})"
                          for s in ("auto", "reg") if f"warp_{s}_gs" in row), flush=True)
    try:
        import subprocess
        card = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                              text=True).stdout.strip()
    except OSError:
        card = "?"
    (out / "ceiling.json").write_text(json.dumps({"card": card, "check": log, "rows": rows}, indent=1))
    md = [f"# CUDA C++ ceiling of the q-model REG scheme against Warp ({card}, Philox4x32-{args.rounds})", "",
          *[f"* {x}" for x in log], "",
          "| shape | precision | ceiling G/s (regs, local B, blocks/SM) | warp auto G/s (scheme) | auto / ceiling | "
          "warp[reg] G/s | reg / ceiling | same counts |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]

    def c(r, k, fmt):
        return format(r[k], fmt) if k in r and r[k] is not None else "–"

    for r in rows:
        same = [str(r[k]) for k in ("warp_auto_same_counts", "warp_reg_same_counts") if k in r]
        md.append(f"| {r['shape']} {r['silos']} x {r['columns']} x {r['rows']} | {r['precision']} | "
                  f"{r['ceiling_gs']:.0f} ({r['registers']}, {r['local_bytes']}, {r['ceiling_min_blocks']}) | {c(r, 'warp_auto_gs', '.0f')} "
                  f"({r.get('warp_auto_scheme', '–')}) | {c(r, 'warp_auto_ratio', '.2f')} | {c(r, 'warp_reg_gs', '.0f')} | "
                  f"{c(r, 'warp_reg_ratio', '.2f')} | {' / '.join(same) or '–'} |")
    (out / "ceiling.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.cuda_ceiling", description=__doc__.split("\n")[0])
    ap.add_argument("--host-check", action="store_true", help="CPU only: the host build (and nvcc's) against NumPy")
    ap.add_argument("--no-nvcc", action="store_true", help="with --host-check: skip the nvcc build")
    ap.add_argument("--arch", default="sm_90")
    ap.add_argument("--shapes", default="narrow32,narrow")
    ap.add_argument("--precisions", default="float32,float64")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=10, choices=[7, 10], help="Philox rounds of the ceiling")
    ap.add_argument("--no-warp", action="store_true", help="time the ceiling only")
    ap.add_argument("--build-dir", default=None, help="where the shared libraries are cached (default: a temp dir)")
    ap.add_argument("--out", default="benchmarks/results/ceiling")
    args = ap.parse_args(argv)
    host_check(args) if args.host_check else gpu(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
