"""One kernel launch per case for Nsight Compute, and the roofline table from its reports (issue 19).

``python -m benchmarks.roofline --case CASE`` builds the case's benchmark scene and runs one batch on CUDA
(no warm-up batch: the first launch of the kernel named in :data:`CASES` is full size), so that

    ncu --kernel-name regex:KERNEL --launch-skip SKIP --launch-count 1 --section SpeedOfLight \\
        --section ComputeWorkloadAnalysis --section Occupancy python -m benchmarks.roofline --case CASE

profiles exactly one representative launch (``benchmarks/gpu_run.sh t11e`` runs every case).  Then
``python -m benchmarks.roofline --summarise DIR`` reads DIR/ncu_CASE.txt and writes DIR/roofline.md: per kernel
its duration, the issue slots busy (the fraction of the instruction-issue bound achieved: the bound of the
on-chip schemes, whose state lives in registers), the compute (SM) and memory throughputs and the DRAM
throughput (the bound of the memory-resident ones) as percentages of the card's peak.
"""
from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

# case -> (what it is, kernel-name regex, launches to skip, scene builder arguments, environment)
CASES = {
    "q-reg": ("q-model REG, narrow 32768 x 64 x 1024, f32", "sweep", 0, ("q", 32768, 64, 1024), {}),
    "q-sweep": ("q-model SWEEP, narrow 32768 x 64 x 1024, f32", "sweep", 0, ("q", 32768, 64, 1024),
                {"GRAINSTRESS_WARP_SCHEME": "sweep"}),
    "q-tile": ("q-model TILE, medium 1024 x 1024 x 256, f32", "tiles", 0, ("q", 1024, 1024, 256), {}),
    "q-wide": ("q-model TILE, wide 4 x 2^22 x 64, f32", "tiles", 0, ("q", 4, 1 << 22, 64), {}),
    "t-reg": ("tensorial REG, narrow 32768 x 32 x 256, f32", "sweep", 0, ("t", 32768, 32, 256), {}),
    "t-sweep": ("tensorial SWEEP, narrow 32768 x 64 x 256, f32", "sweep", 0, ("t", 32768, 64, 256),
                {"GRAINSTRESS_WARP_SCHEME": "sweep"}),
    "char": ("characteristics step, 1024 points x 2048 realisations, f64", "step", 10, ("c", 2048, 1024, 200), {}),
}
METRICS = {"Duration": "duration", "Issue Slots Busy": "issue %", "Compute (SM) Throughput": "SM %",
           "Memory Throughput": "memory %", "DRAM Throughput": "DRAM %", "Registers Per Thread": "registers",
           "Achieved Occupancy": "occupancy %"}


def scene(kind: str, silos: int, columns: int, rows: int, device: str):
    import grainstress

    from .shapes import bench_scene, tensorial_scene

    if kind == "q":
        return bench_scene(silos, columns, rows, "float32", "warp", device)
    if kind == "t":
        return tensorial_scene(silos, columns, rows, "float32", "warp", device)
    return grainstress.Scene.from_dict({
        "silo": {"width": columns, "height": rows},
        "model": {"kind": "characteristics", "c0": 1.0, "delta": 0.1, "restart_depth": 10.0},
        "ensemble": {"realisations": silos, "batch": silos},
        "observe": {"depths": [rows], "histogram": {"bins": 100, "u_max": 5.0}, "profile": True},
        "run": {"backend": "warp", "device": device, "precision": "float64"}})


def run_case(case: str, device: str = "cuda", scale: int = 1) -> None:
    """One batch of the case's scene (``scale`` divides its realisations: a smoke run on the CPU)."""
    from grainstress.models.registry import make_kernel

    _, _, _, (kind, silos, columns, rows), env = CASES[case]
    os.environ.pop("GRAINSTRESS_WARP_SCHEME", None)
    os.environ.update(env)
    silos = max(32, silos // scale)
    kernel = make_kernel(scene(kind, silos, columns, rows, device))
    kernel.run_batch(0, silos)


def summarise(directory: Path) -> str:
    """The roofline table of the ncu reports DIR/ncu_CASE.txt (first profiled launch of each)."""
    lines = ["| case | kernel | " + " | ".join(METRICS.values()) + " |",
             "| --- | --- | " + " | ".join("---" for _ in METRICS) + " |"]
    for case, (what, *_rest) in CASES.items():
        path = directory / f"ncu_{case}.txt"
        if not path.exists():
            continue
        text = path.read_text(errors="replace")
        got = {}
        for metric, label in METRICS.items():
            m = re.search(rf"^\s+{re.escape(metric)}\s+(\S+)?\s+([\d.,]+)\s*$", text, re.M)
            if m:
                got[label] = (m.group(2) + (f" {m.group(1)}" if metric == "Duration" and m.group(1) else "")).strip()
        lines.append(f"| {case} | {what} | " + " | ".join(got.get(v, "–") for v in METRICS.values()) + " |")
    out = "\n".join(lines) + "\n"
    (directory / "roofline.md").write_text(out)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.roofline", description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=sorted(CASES))
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--scale", type=int, default=1, help="divide the realisations (a CPU smoke run)")
    ap.add_argument("--summarise", type=Path, default=None, metavar="DIR")
    ap.add_argument("--list", action="store_true", help="print CASE KERNEL_REGEX SKIP per line (for the shell)")
    a = ap.parse_args(argv)
    if a.list:
        for case, (_, rx, skip, _, _) in CASES.items():
            print(case, rx, skip)
    elif a.summarise:
        print(summarise(a.summarise))
    else:
        run_case(a.case, a.device, a.scale)


if __name__ == "__main__":
    main()
