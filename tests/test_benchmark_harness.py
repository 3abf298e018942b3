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
    assert len(rows) == len(FAMILIES) + 1 + len(GEOMETRIES) - 1      # + uniform q on Philox-7
    assert all(x["error"] is None and x["rate"] > 0 for x in rows), rows
    assert (tmp_path / "q3d_probe.md").exists()
