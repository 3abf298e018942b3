"""The command line's own options: ``--version`` names the version and the git revision; logs are
WARNING and above unless ``--verbose``, Dask's included (a loopback cluster of 2 workers under
``-q`` prints nothing at all).  Exact string checks: nothing here is statistical."""
from __future__ import annotations

import subprocess
import sys

from typer.testing import CliRunner

import grainstress
from grainstress.cli import app
from grainstress.version import git_revision

TINY = ["--set", "silo.width=32", "--set", "silo.height=16", "--set", "ensemble.realisations=64",
        "--set", "observe.depths=[16]", "--set", "observe.response.depths=[16]", "--set", "run.backend='numpy'"]


def _grainstress(*args, cwd):
    return subprocess.run([sys.executable, "-m", "grainstress", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_version_prints_version_and_git_revision():
    r = CliRunner().invoke(app, ["--version"])
    assert r.exit_code == 0
    assert r.output.strip() == f"grainstress {grainstress.__version__} (git {git_revision()})"


def test_dask_logs_are_silent_under_quiet_without_verbose(tmp_path):
    # before the fix: ~33 lines of distributed INFO (scheduler, nannies, workers) on stderr
    r = _grainstress("run", "default", "-o", str(tmp_path / "d.h5"), "-q", "--workers", "2", *TINY, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (r.stdout, r.stderr) == ("", "")


def test_verbose_shows_info_messages(tmp_path):
    r = _grainstress("--verbose", "run", "default", "-o", str(tmp_path / "v.h5"), "-q", *TINY, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "grainstress: ensemble.batch = auto ->" in r.stderr
    quiet = _grainstress("run", "default", "-o", str(tmp_path / "q.h5"), "-q", *TINY, cwd=tmp_path)
    assert quiet.returncode == 0 and quiet.stderr == ""
