"""Shared pieces of the hostile-input suite: a tiny scene, the CLI run in-process, and the checks every
hostile case makes (exit status, no traceback, the message names the key or the failed check, no
stray file left)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

import grainstress
from grainstress.cli import app

# a scene that runs in ~0.1 s on the NumPy backend: three batches of one granule, every observable
# the checks look at (profile, histogram, response with samples, correlation)
TINY = """\
name = "tiny"
[silo]
width = 16
height = 8
[ensemble]
realisations = 96
seed = 3
batch = 32
[observe]
depths = [4, 8]
histogram = { bins = 8, u_max = 4.0 }
response = { depths = [8], samples = 2 }
correlation = { max_lag = 3 }
[run]
backend = "numpy"
"""

# the repository root, so that subprocesses import this checkout's grainstress
ROOT = Path(grainstress.__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200"}


def cli(*args: str, cwd: Path | None = None):
    """``grainstress ARGS`` in this process (typer's CliRunner), from the folder ``cwd``."""
    old = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        return CliRunner(env={"COLUMNS": "200"}).invoke(app, [str(a) for a in args])
    finally:
        os.chdir(old)


def cli_subprocess(*args: str, cwd: Path, timeout: float = 120, preexec=None) -> subprocess.CompletedProcess:
    """``python -m grainstress ARGS`` in a process of its own (for rlimits, kills and concurrency)."""
    return subprocess.run([sys.executable, "-m", "grainstress", *map(str, args)], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=preexec)


def output_of(result) -> str:
    """Everything a CliRunner result or a CompletedProcess printed."""
    if isinstance(result, subprocess.CompletedProcess):
        return result.stdout + result.stderr
    return result.output


def code_of(result) -> int:
    return result.returncode if isinstance(result, subprocess.CompletedProcess) else result.exit_code


def assert_refused(result, code: int, names: str | tuple[str, ...], folder: Path, expected: set[str],
                   max_chars: int = 4000) -> None:
    """The hostile-case contract: exit status ``code``; no traceback (nor an exception escaping the command);
    the message names ``names`` (each of them); a short message; and ``folder`` holds exactly ``expected``."""
    out = output_of(result)
    assert code_of(result) == code, (code_of(result), out[-2000:])
    assert "Traceback" not in out, out[-3000:]
    if not isinstance(result, subprocess.CompletedProcess):
        assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    for name in (names if isinstance(names, tuple) else (names,)):
        assert name in out, (name, out[-2000:])
    assert len(out) <= max_chars, len(out)
    left = {p.name for p in folder.iterdir()}
    assert left == expected, ("stray or missing files", left ^ expected)
