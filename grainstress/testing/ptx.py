"""The PTX of a Warp module, compiled for a GPU architecture on a machine without one.

Warp's bundled NVRTC compiles a module for ``sm_<arch>`` without a driver
(``wp.compile_aot_module(..., use_ptx=True)``).  PTX is not SASS (ptxas still
allocates registers and schedules), but branches, local memory (a register
spill or a dynamically indexed vector) and code size are visible in it: the
tests of the register schemes assert on them, and ``python -m benchmarks.ptx``
prints them.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path


def compile_ptx(module: str, arch: int, module_dir) -> Path:
    """The PTX file of Warp module ``module`` for ``sm_<arch>``, written into ``module_dir`` (made if missing)."""
    import warp as wp

    Path(module_dir).mkdir(parents=True, exist_ok=True)
    return Path(wp.compile_aot_module(module, arch=arch, use_ptx=True, module_dir=str(module_dir))[0])


def module_ptx(module: str, arch: int = 90) -> dict:
    """{kernel entry name: (opcodes, basic blocks)} of Warp module ``module`` (see :func:`instructions`)."""
    with tempfile.TemporaryDirectory() as tmp:
        ptx = compile_ptx(module, arch, tmp).read_text(errors="replace")
    out = {}
    for entry in re.split(r"\n\.visible \.entry ", ptx)[1:]:
        out[entry.split("(")[0]] = instructions(entry)
    return out


def instructions(body: str):
    """The opcodes of a PTX function body, and its basic blocks as (label, [opcodes]): a block starts at a
    label or after a branch (``label+``: the fall-through of a branch that ended the block at ``label``)."""
    ops, blocks, label, cur = [], [], "entry", []
    for line in body.splitlines():
        if line.startswith("$L"):
            blocks.append((label, cur))
            label, cur = line.strip().rstrip(":"), []
        elif line.startswith("\t") and line.strip() and not line.strip().startswith((".", "//", "{", "}", ")")):
            op = line.split()[0]
            if op.startswith("@"):          # predicated: the opcode is the next word
                op = line.split()[1]
            ops.append(op)
            cur.append(op)
            if op.startswith(("bra", "ret", "exit")):     # a branch ends the block; its fall-through is another
                blocks.append((label, cur))
                label, cur = f"{label}+", []
    blocks.append((label, cur))
    return ops, blocks
