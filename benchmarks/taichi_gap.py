"""What Taichi's q-model kernel compiles to on CUDA, beside Warp's: ``python -m benchmarks.taichi_gap --out DIR``.

Issue 19 asks Taichi's CUDA kernels to come within 1.5× of Warp's, or for a profile that shows what in
Taichi's code generation prevents it.  This script times both backends' ``kernel.run_batch`` on one
benchmark shape (:func:`benchmarks.shapes.bench_scene`, N = 2, uniform q, histogram at the bottom) in one
process, then compares the code they run:

* Taichi's PTX, written by Taichi itself (``GRAINSTRESS_TAICHI_ASM=1``,
  :mod:`grainstress.backends.taichi.runtime`; the working directory is ``DIR/taichi``);
* Warp's PTX of the same scene's module (:func:`grainstress.testing.ptx` route: ``wp.compile_aot_module``);
* for each, ``ptxas -v`` (registers, spill stores/loads, stack frame) and the SASS opcode mix of the
  largest kernel (``cuobjdump -sass``), when the CUDA toolkit is on the machine.

A register spill, 64-bit integer arithmetic in the Philox rounds (``IMAD.WIDE`` against a 64 × 64
multiply), float64 where float32 was asked, or row traffic through local memory show up directly in
these counts.  Results: ``taichi_gap.md`` and ``.json`` in ``DIR`` (Nsight Compute is run on the same
script by ``benchmarks/gpu_run.sh taichiprof``).
"""
from __future__ import annotations

import argparse
import collections
import glob
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

from .shapes import SHAPES, bench_scene, time_kernel


def toolkit(name: str) -> str | None:
    """Path of a CUDA toolkit program (ptxas, cuobjdump), or None."""
    return shutil.which(name) or next(iter(sorted(glob.glob(f"/usr/local/cuda*/bin/{name}"))), None)


def sass_mix(ptx: Path, arch: int) -> dict:
    """ptxas -v on ``ptx`` and the SASS opcode counts per kernel entry: {entry: {registers, spill, mix}}."""
    ptxas, cuobjdump = toolkit("ptxas"), toolkit("cuobjdump")
    if not ptxas:
        return {"error": "no ptxas on this machine"}
    cubin = ptx.with_suffix(".cubin")
    text = ptx.read_text(errors="replace")
    if "\0" in text:           # NVRTC's PTX string keeps its terminating NUL, which ptxas reads as a bad EOF
        text = text.replace("\0", "")
        ptx = ptx.with_name(ptx.stem + ".clean.ptx")
        ptx.write_text(text)
    p = subprocess.run([ptxas, f"-arch=sm_{arch}", "-v", str(ptx), "-o", str(cubin)], capture_output=True, text=True)
    m = re.search(r"Unsupported \.version [\d.]+; current version is '([\d.]+)'", p.stderr)
    if p.returncode and m:      # a newer NVRTC (Warp's) than this toolkit: the PTX ISA line is lowered to its own
        text = re.sub(r"^\.version [\d.]+", f".version {m.group(1)}", text, count=1, flags=re.M)
        ptx = ptx.with_name(ptx.stem + f".isa{m.group(1)}.ptx")
        ptx.write_text(text)
        p = subprocess.run([ptxas, f"-arch=sm_{arch}", "-v", str(ptx), "-o", str(cubin)], capture_output=True,
                           text=True)
    out: dict = {}
    entry = None
    for line in p.stderr.splitlines():
        m = re.search(r"Compiling entry function '([^']+)'", line)
        if m:
            entry = m.group(1)
            out[entry] = {}
        m = re.search(r"(\d+) bytes stack frame, (\d+) bytes spill stores, (\d+) bytes spill loads", line)
        if m and entry:
            out[entry].update(stack=int(m.group(1)), spill_stores=int(m.group(2)), spill_loads=int(m.group(3)))
        m = re.search(r"Used (\d+) registers", line)
        if m and entry:
            out[entry]["registers"] = int(m.group(1))
    if p.returncode:
        return {"error": p.stderr[-400:]}
    if cuobjdump:
        sass = subprocess.run([cuobjdump, "-sass", str(cubin)], capture_output=True, text=True).stdout
        for block in re.split(r"\n\s+Function : ", sass)[1:]:
            name = block.split("\n")[0].strip()
            ops = re.findall(r"/\*[0-9a-f]{4,}\*/\s+(?:@!?U?P\w+\s+)?([A-Z][A-Z0-9_.]*)", block)
            if name in out:
                out[name]["instructions"] = len(ops)
                out[name]["mix"] = dict(collections.Counter(o.split(".")[0] for o in ops).most_common(24))
    return out


def module_sass(module: str, arch: int, dest: Path) -> dict:
    """:func:`sass_mix` of Warp module ``module``, its PTX compiled into ``dest``."""
    from grainstress.testing.ptx import compile_ptx

    return sass_mix(compile_ptx(module, arch, dest), arch)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.taichi_gap", description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--shape", default="narrow", help="a gpu shape of benchmarks/shapes.py")
    ap.add_argument("--silos", type=int, default=0, help="realisations (default: the shape's)")
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--backends", default="warp,taichi")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--arch", type=int, default=90)
    ap.add_argument("--analyse", action="store_true", help="only re-analyse the PTX of a finished run in --out")
    a = ap.parse_args(argv)
    if a.analyse:
        analyse(Path(a.out).resolve(), a.arch)
        return
    out = Path(a.out).resolve()
    (out / "taichi").mkdir(parents=True, exist_ok=True)
    (out / "warp").mkdir(parents=True, exist_ok=True)
    silos, columns, rows = SHAPES["gpu"][a.shape] if a.device == "cuda" else SHAPES["ci"]["narrow"]
    silos = a.silos or silos
    result = {"shape": [silos, columns, rows], "precision": a.precision, "device": a.device, "backends": {}}
    here = os.getcwd()
    for backend in a.backends.split(","):
        if backend == "taichi":
            os.environ["GRAINSTRESS_TAICHI_ASM"] = "1"
            os.chdir(out / "taichi")               # Taichi writes its assembly to the working directory
        try:
            sc = bench_scene(silos, columns, rows, a.precision, backend, a.device)
            best, kernel = time_kernel(sc, silos, a.repeat)
        finally:
            os.chdir(here)
        rate = silos * columns * rows / best / 1e9
        row = {"rate": rate, "seconds": best}
        if backend == "warp" and a.device == "cuda":
            from grainstress.testing.ptx import compile_ptx

            ptx = [compile_ptx(kernel.k.module, a.arch, out / "warp")]
        else:
            ptx = [Path(p) for p in sorted(glob.glob(str(out / backend / "*")))
                   if p.endswith((".ptx", ".s")) or "nvptx" in p]
        row["ptx"] = {p.name: p.stat().st_size for p in ptx}
        result["backends"][backend] = row
        print(f"{backend}: {rate:.1f} G/s ({a.shape} {a.precision})", flush=True)
    (out / "taichi_gap.json").write_text(json.dumps(result, indent=1))
    if a.device == "cuda":
        analyse(out, a.arch)


def kernel_ptx(out: Path, backend: str) -> list[Path]:
    """The PTX files of ``backend`` under ``out`` that define a kernel of the scene (Taichi repeats its runtime
    module's functions, ``runtime_*``, in every file; those are left out)."""
    found = []
    for p in sorted((out / backend).glob("*.ptx")):
        if ".clean" in p.name or ".isa" in p.name:
            continue
        entries = re.findall(r"\.entry\s+([A-Za-z0-9_]+)", p.read_text(errors="replace"))
        if any(not e.startswith("runtime_") for e in entries):
            found.append(p)
    return found


def analyse(out: Path, arch: int = 90):
    """ptxas/SASS counts of every scene kernel in ``out`` (a finished run's directory; run again on another
    machine with the CUDA toolkit when the GPU machine lacked it), into taichi_gap.json/.md."""
    result = json.loads((out / "taichi_gap.json").read_text())
    for backend, row in result["backends"].items():
        row["sass"] = {}
        for ptx in kernel_ptx(out, backend):
            for name, k in sass_mix(ptx, arch).items():
                if not name.startswith("runtime_"):
                    row["sass"][name] = k
    (out / "taichi_gap.json").write_text(json.dumps(result, indent=1))
    silos, columns, rows = result["shape"]
    lines = [f"# Taichi against Warp, q-model {silos} x {columns} x {rows}, {result['precision']}, {result['device']}",
             ""]
    for backend, row in result["backends"].items():
        lines.append(f"## {backend}: {row['rate']:.1f} G site-updates/s")
        for name, k in (row.get("sass") or {}).items():
            if not isinstance(k, dict) or "registers" not in k:
                lines.append(f"- {name}: {k}")
                continue
            lines.append(f"- `{name[:80]}`: {k.get('registers')} registers, spill {k.get('spill_stores')}/"
                         f"{k.get('spill_loads')} B, stack {k.get('stack')} B, {k.get('instructions', '?')} SASS "
                         f"instructions: " + ", ".join(f"{o} {n}" for o, n in (k.get("mix") or {}).items()))
        lines.append("")
    (out / "taichi_gap.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return result


if __name__ == "__main__":
    main()
