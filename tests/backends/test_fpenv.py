"""Initialising Taichi through grainstress leaves the process's main thread with IEEE subnormals.

``ti.init`` sets flush-to-zero in the calling thread; afterwards NumPy and Warp CPU results there would
round subnormals to 0, so a NumPy run's bits would depend on whether Taichi ran earlier in the process
(grainstress/backends/fpenv.py).  Each case runs in a fresh interpreter: the first shows that raw
``ti.init`` does flush (else the second tests nothing), the second that ``runtime.ensure`` does not, and
that a NumPy q-model response with subnormal sites is then bit-identical to a process without Taichi."""
from __future__ import annotations

import subprocess
import sys

import pytest

from tests.hostile.helpers import ENV

pytest.importorskip("taichi")

PROBE = "import numpy as np\nprint(float('1e-320') == 0.0, (np.array([2.0 ** -60]) * 1e-300)[0] == 0.0)\n"
RESPONSE = """
import hashlib, sys
if sys.argv[1] == "taichi":
    from grainstress.backends.taichi import runtime
    runtime.ensure("cpu")
import grainstress
from grainstress.scene import builtin_scene
s = builtin_scene("default").replace(**{"silo.width": 1024, "silo.height": 1060, "observe.depths": [1060],
    "observe.response.depths": [1060], "ensemble.realisations": 4, "run.backend": "numpy",
    "observe.correlation": None, "observe.histogram": None})
r = grainstress.run(s).dataset.response_mean.values
print(hashlib.sha256(r.tobytes()).hexdigest(), int(((r != 0) & (abs(r) < 2.2250738585072014e-308)).sum()))
"""


def _run(code: str, *args: str) -> str:
    out = subprocess.run([sys.executable, "-c", code, *args], env=ENV, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip().splitlines()[-1]


def test_raw_ti_init_flushes_and_grainstress_init_does_not():
    raw = "import taichi as ti\nti.init(arch=ti.cpu, log_level=ti.ERROR)\n" + PROBE
    ours = "from grainstress.backends.taichi import runtime\nruntime.ensure('cpu')\n" + PROBE
    assert _run(raw) == "True True"            # Taichi's own setting (the premise)
    assert _run(ours) == "False False"         # given back to IEEE by backends/fpenv.kept


def test_numpy_bits_do_not_depend_on_taichi_having_run():
    plain, after = _run(RESPONSE, "plain"), _run(RESPONSE, "taichi")
    assert int(plain.split()[1]) > 0, "the scene no longer has subnormal sites: it tests nothing"
    assert after == plain
