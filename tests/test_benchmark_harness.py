"""``python -m benchmarks kernels`` runs every model's rows (at CI size, NumPy only).

The GPU sessions run this command on a lent card, where a broken harness costs device time that
cannot be had back; the q-model rows once failed on a name the layout move had removed. The
rates themselves are not asserted (a timed unit test proves nothing about performance): only
that each model's rows were timed, with no error, on the shapes the size defines.
"""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_kernel_benchmark_times_every_model_at_ci_size(tmp_path):
    out = tmp_path / "k"
    r = subprocess.run([sys.executable, "-m", "benchmarks", "kernels", "--size", "ci", "--backends", "numpy",
                        "--models", "q,tensorial,q3d,tensorial3d", "--repeat", "1", "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads((out / "kernels.json").read_text())["rows"]
    errors = [(x["shape"], x["backend"], x["error"]) for x in rows if x["error"]]
    assert not errors, errors
    from benchmarks.kernels import SHAPES
    q_shapes = {x["shape"] for x in rows if x["backend"] == "numpy" and x["shape"] in SHAPES["ci"]}
    assert q_shapes == set(SHAPES["ci"]), q_shapes          # the q-model on every CI shape
    shapes = {x["shape"] for x in rows}
    assert {"layers"} <= shapes, shapes                       # the 2+1-D rows
    assert all(x["site_updates_per_s"] > 0 for x in rows)
    assert (out / "kernels.md").exists()


def test_q3d_probe_times_every_family_and_geometry_at_ci_size(tmp_path):
    """``python -m benchmarks.q3d_probe`` (a GPU phase): each q family and thread geometry gives a rate."""
    r = subprocess.run([sys.executable, "-m", "benchmarks.q3d_probe", "--size", "ci", "--device", "cpu",
                        "--precisions", "float32", "--repeat", "1", "--out", str(tmp_path)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    from benchmarks.q3d_probe import FAMILIES, GEOMETRIES
    from grainstress.models.q3d.warp.kernel import Q3Kernel
    from grainstress.models.q3d.warp.spec import SEGMENT
    assert GEOMETRIES[0] == (Q3Kernel.strip_calls, SEGMENT)  # the first row is the kernel's own geometry
    rows = json.loads((tmp_path / "q3d_probe.json").read_text())["rows"]
    # each family plain and prefetching, uniform q on Philox-7, then the other geometries
    assert len(rows) == 2 * len(FAMILIES) + 1 + len(GEOMETRIES) - 1
    assert sum(x["prefetch"] for x in rows) == len(FAMILIES)
    assert all(x["error"] is None and x["rate"] > 0 for x in rows), rows
    assert (tmp_path / "q3d_probe.md").exists()


def test_the_ceiling_benchmarks_warp_rows_count_every_site():
    """``benchmarks.cuda_ceiling``'s Warp rows (timed beside the CUDA C++ kernel; the tenth session's GPU call lost
    them to a kernel that returns its granules stacked): Warp on the CPU, every grain of the bottom row counted
    once in the histogram the ceiling's counts are compared with."""
    from benchmarks.cuda_ceiling.__main__ import warp_rate

    silos, cols = 40, 32
    gs, scheme, counts = warp_rate((silos, cols, 9), "float32", "auto", 1, device="cpu")
    assert gs > 0 and scheme in ("reg", "tile", "sweep", "rows")
    assert counts.sum() == silos * cols


def test_taichi_gap_times_both_backends_and_keeps_taichis_assembly(tmp_path):
    """``python -m benchmarks.taichi_gap`` (a GPU phase, with Nsight Compute around it) on the CPU: both rates,
    and Taichi's generated assembly written under OUT/taichi (GRAINSTRESS_TAICHI_ASM, in a child process so
    that this process's Taichi runtime is not the one configured)."""
    r = subprocess.run([sys.executable, "-m", "benchmarks.taichi_gap", "--device", "cpu", "--repeat", "1",
                        "--out", str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    result = json.loads((tmp_path / "taichi_gap.json").read_text())
    assert set(result["backends"]) == {"warp", "taichi"}
    assert all(row["rate"] > 0 for row in result["backends"].values())
    assert result["backends"]["taichi"]["ptx"], "Taichi wrote no assembly"


def test_endtoend_times_the_cli_with_and_without_its_figure_at_ci_size(tmp_path):
    """``python -m benchmarks endtoend`` (a GPU phase of issue 19): every timing of the ensemble scene is made."""
    r = subprocess.run([sys.executable, "-m", "benchmarks", "endtoend", "--size", "ci", "--scenes", "ensemble",
                        "--out", str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    (row,) = json.loads((tmp_path / "endtoend.json").read_text())["rows"]
    for key in ("kernel_gs", "kernel_same_scene_gs", "cli_gs", "cli_no_figure_gs", "api_gs"):
        assert row[key] > 0, key
    assert row["figure_s"] > 0 and (tmp_path / "endtoend.md").exists()


def test_roofline_runs_its_cases_and_reads_nsight_computes_report(tmp_path):
    """``python -m benchmarks.roofline`` (GPU phase t11e, under Nsight Compute): each case's batch runs (here on
    the CPU, a few realisations), and the table takes each metric from the first profiled launch."""
    from benchmarks.roofline import CASES, run_case, summarise

    for case in ("q-reg", "t-sweep", "char"):
        run_case(case, "cpu", scale=1 << 12)
    report = """  _register_sweep (128, 1, 1)x(256, 1, 1), Context 1, Stream 7, Device 0, CC 9.0
    DRAM Throughput                   %          0.13
    Duration                         ms          2.03
    Memory Throughput                 %          0.66
    Compute (SM) Throughput           %         69.97
    Issue Slots Busy               %        56.25
    Registers Per Thread             register/thread             250
    Achieved Occupancy                        %        12.50
  _register_sweep (128, 1, 1)x(256, 1, 1), Context 1, Stream 7, Device 0, CC 9.0
    Duration                         ms          9.99
"""
    (tmp_path / "ncu_q-reg.txt").write_text(report)
    table = summarise(tmp_path)
    row = [line for line in table.splitlines() if line.startswith("| q-reg |")][0]
    assert row == f"| q-reg | {CASES['q-reg'][0]} | 2.03 ms | 56.25 | 69.97 | 0.66 | 0.13 | 250 | 12.50 |"
    assert (tmp_path / "roofline.md").read_text() == table
