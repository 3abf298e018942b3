"""Scene floats are read exactly, subnormals included, also in a process whose CPU flushes them to zero
(Taichi's CPU backend leaves flush-to-zero set after ``ti.init``): a tiny load must be refused by name,
never read as an absent one."""
from __future__ import annotations

import struct
import subprocess
import sys

import pytest

from grainstress.scene.parsing import exact_float, parse_toml
from tests.hostile.helpers import ENV, TINY

LITERALS = ["1e-320", "-1e-320", "5e-324", "2.4e-324", "2.5e-324", "2.2250738585072009e-308", "1e-310",
            "0.0", "-0.0", "1.5", "1_000.25", "inf", "-inf", "1e308", "4.9406564584124654e-324"]


def bits(x: float) -> int:
    return struct.unpack("<Q", struct.pack("<d", x))[0]


@pytest.fixture(scope="module")
def ieee_bits():
    """The bits of float(literal) in a fresh interpreter (no library has changed its CPU mode there): the IEEE
    reference, whatever this process has loaded."""
    code = ("import struct, sys\nassert float('5e-324') != 0.0\n"
            "for t in sys.argv[1:]: print(struct.unpack('<Q', struct.pack('<d', float(t.replace('_', ''))))[0])")
    out = subprocess.run([sys.executable, "-c", code, *LITERALS], capture_output=True, text=True, timeout=60,
                         check=True)
    return dict(zip(LITERALS, map(int, out.stdout.split())))


@pytest.mark.parametrize("text", LITERALS)
def test_exact_float_matches_ieee_parsing_bit_for_bit(text, ieee_bits):
    # in this process too, flush-to-zero or not (Taichi may have been initialised by an earlier test)
    assert bits(exact_float(text)) == ieee_bits[text]


def test_nan_literal_stays_nan():
    assert exact_float("nan") != exact_float("nan")


CHILD = """
import struct, taichi as ti
ti.init(arch=ti.cpu, log_level=ti.ERROR)
from grainstress.scene.parsing import parse_toml
from grainstress.scene import Scene
assert float("1e-320") == 0.0, "Taichi no longer sets flush-to-zero; this test no longer tests anything"
v = parse_toml("B0 = 1e-320")["B0"]
print(struct.unpack("<Q", struct.pack("<d", v))[0])
try:
    Scene.from_toml_text('''%s''')
except Exception as err:
    print(type(err).__name__, repr(str(err)))
"""


def test_subnormal_load_is_refused_where_the_cpu_flushes_to_zero(ieee_bits):
    pytest.importorskip("taichi")
    scene = TINY + '[load]\noverload = { kind = "uniform", B0 = 1e-320 }\n'
    out = subprocess.run([sys.executable, "-c", CHILD % scene], env=ENV, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    lines = out.stdout.strip().splitlines()
    assert int(lines[-2]) == ieee_bits["1e-320"]  # the parsed load keeps its bits
    assert lines[-1].startswith("SceneError") and "load.overload.B0" in lines[-1], lines[-1]
