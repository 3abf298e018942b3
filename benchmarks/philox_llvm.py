"""How LLVM's NVPTX back end compiles Philox's ``mulhilo``, without a GPU: ``python -m benchmarks.philox_llvm``.

Taichi compiles kernels with LLVM.  This writes ten Philox4x32 rounds as LLVM IR in two forms, ``wide`` (the
low word truncated from the 64-bit product, as :mod:`grainstress.formulae.philox` spelled it for every backend
until the eleventh session) and ``narrow`` (the low word multiplied again in 32 bits, Taichi's ``lo32`` on
CUDA), each with the key a kernel parameter (ten key bumps computed) and a constant (folded, as in a kernel
making many calls under one seed: Warp's 40 instructions a call are counted that way), runs ``opt -O3`` and
``llc -march=nvptx64`` on each, assembles the PTX with ``ptxas`` for sm_90 and
counts the PTX and SASS instructions (``cuobjdump``).  Needs ``opt``, ``llc``, ``ptxas`` and ``cuobjdump`` on
the PATH.
"""
from __future__ import annotations

import collections
import re
import subprocess
import tempfile
from pathlib import Path

M0, M1, W0, W1 = 0xD2511F53, 0xCD9E8D57, 0x9E3779B9, 0xBB67AE85


def _s32(v: int) -> int:
    return v - (1 << 32) if v >= 1 << 31 else v


def ir(variant: str, rounds: int = 10, const_key: bool = False) -> str:
    """One kernel storing the xor of the four words of a Philox4x32 of ``rounds`` rounds; with ``const_key`` the
    key is a constant, so its schedule folds away as in a kernel that makes many calls under one seed (the key
    bumps are then computed once per thread, not once per call)."""
    lines = ['target triple = "nvptx64-nvidia-cuda"', "",
             "define void @k(i32* %out, i32 %c0, i32 %c1, i32 %c2, i32 %c3, i32 %k0, i32 %k1) {", "entry:"]
    count = [0]

    def tmp(expr: str) -> str:
        count[0] += 1
        lines.append(f"  %t{count[0]} = {expr}")
        return f"%t{count[0]}"

    def mulhilo(m: int, c: str):
        p = tmp(f"mul i64 {tmp(f'zext i32 {c} to i64')}, {m}")
        hi = tmp(f"trunc i64 {tmp(f'lshr i64 {p}, 32')} to i32")
        lo = tmp(f"trunc i64 {p} to i32") if variant == "wide" else tmp(f"mul i32 {c}, {_s32(m)}")
        return hi, lo

    c0, c1, c2, c3, k0, k1 = "%c0", "%c1", "%c2", "%c3", "%k0", "%k1"
    if const_key:
        k0, k1 = 0x2545F491, 0x1B873593
    for _ in range(rounds):
        hi0, lo0 = mulhilo(M0, c0)
        hi1, lo1 = mulhilo(M1, c2)
        key0, key1 = (_s32(k0), _s32(k1)) if const_key else (k0, k1)
        c0, c1, c2, c3 = (tmp(f"xor i32 {tmp(f'xor i32 {hi1}, {c1}')}, {key0}"), lo1,
                          tmp(f"xor i32 {tmp(f'xor i32 {hi0}, {c3}')}, {key1}"), lo0)
        if const_key:
            k0, k1 = (k0 + W0) % (1 << 32), (k1 + W1) % (1 << 32)
        else:
            k0, k1 = tmp(f"add i32 {k0}, {_s32(W0)}"), tmp(f"add i32 {k1}, {_s32(W1)}")
    out = tmp(f"xor i32 {tmp(f'xor i32 {c0}, {c1}')}, {tmp(f'xor i32 {c2}, {c3}')}")
    lines += [f"  store i32 {out}, i32* %out", "  ret void", "}", "", "!nvvm.annotations = !{!0}",
              '!0 = !{void (i32*, i32, i32, i32, i32, i32, i32)* @k, !"kernel", i32 1}']
    return "\n".join(lines) + "\n"


def counts(variant: str, tmpdir: Path, const_key: bool = False) -> tuple[collections.Counter, collections.Counter]:
    """(PTX opcode counts, SASS opcode counts) of the variant's kernel."""
    src, opt, ptx, cubin = (tmpdir / f"{variant}{const_key:d}{ext}" for ext in (".ll", ".opt.ll", ".ptx", ".cubin"))
    src.write_text(ir(variant, const_key=const_key))
    subprocess.run(["opt", "-O3", str(src), "-S", "-o", str(opt)], check=True)
    subprocess.run(["llc", "-O3", "-march=nvptx64", "-mcpu=sm_80", str(opt), "-o", str(ptx)], check=True)
    text = re.sub(r"^\.version .*$", ".version 7.0", ptx.read_text(), count=1, flags=re.M)
    ptx.write_text(text)
    subprocess.run(["ptxas", "-arch=sm_90", str(ptx), "-o", str(cubin)], check=True)
    sass = subprocess.run(["cuobjdump", "-sass", str(cubin)], capture_output=True, text=True, check=True).stdout
    p = collections.Counter(m.group(1) for m in re.finditer(r"^\s+([a-z][a-z0-9.]*)\s", text, re.M)
                            if not m.group(1).startswith("."))
    s = collections.Counter(m.group(1).split(".")[0] for m in re.finditer(r"/\*[0-9a-f]{4}\*/\s+([A-Z][A-Z0-9.]*)", sass))
    return p, s


def main() -> None:
    with tempfile.TemporaryDirectory() as t:
        for variant, const_key in (("wide", False), ("narrow", False), ("wide", True), ("narrow", True)):
            p, s = counts(variant, Path(t), const_key)
            work = sum(n for op, n in s.items() if op not in ("NOP", "EXIT", "BRA", "LDC", "ULDC", "STG"))
            print(f"{variant}, key {'constant' if const_key else 'a parameter'}: SASS {work} "
                  "(without NOP/EXIT/BRA/LDC/ULDC/STG): "
                  + ", ".join(f"{op} {n}" for op, n in s.most_common(6))
                  + "; PTX " + ", ".join(f"{op} {n}" for op, n in p.most_common(7)))


if __name__ == "__main__":
    main()
