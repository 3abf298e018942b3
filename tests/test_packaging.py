"""Packaging: a wheel built in a git checkout records its commit (the ``git_revision`` provenance
attribute), h5netcdf is a runtime dependency, and the licence and citation files say what
pyproject says.  Exact comparisons of strings: nothing here is statistical."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

from grainstress import version

ROOT = Path(__file__).resolve().parent.parent


def _git(*args, cwd=ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True).stdout.strip()


def test_built_revision_strips_the_scm_prefix_and_marks_a_dirty_tree():
    sha = "77e8a6b8e63d960aa941fc1ffc1ae3c3c47c4521"
    assert version.built_revision("g" + sha, False, "0.1.1.dev3+g77e8a6b8e") == sha
    assert version.built_revision("g" + sha, True, "0.1.1.dev3+g77e8a6b8e.d20261221") == sha + "-dirty"
    # a wheel built from an sdist: no node in the version file, the commit is in the local version
    assert version.built_revision("", False, "0.1.1.dev3+g77e8a6b8e") == "77e8a6b8e"
    # a release tag has no local part: without a node nothing is known
    assert version.built_revision("", False, "0.2.0") == "unknown"


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="needs git and a git checkout of grainstress")
def test_wheel_built_in_a_git_checkout_records_its_commit(tmp_path):
    """pip wheel of a fresh (shallow) clone, as CI installs it: the wheel's version file names the
    clone's HEAD, so ``git_revision`` of an installed copy is that commit, not "unknown"."""
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", "--depth", "1", ROOT.as_uri(), str(clone)], check=True)
    head = _git("rev-parse", "HEAD", cwd=clone)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path / "dist"),
                    str(clone)], check=True, capture_output=True)
    wheel, = (tmp_path / "dist").glob("grainstress-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        source = z.read("grainstress/_version.py").decode()
    scope: dict = {}
    exec(source, scope)                                   # the generated file: three assignments
    assert version.built_revision(scope["scm_node"], scope["scm_dirty"], scope["version"]) == head
    local = re.search(r"\+g([0-9a-f]+)", scope["version"])   # a development version, of HEAD
    assert local and head.startswith(local.group(1))
    assert "grainstress/py.typed" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") or n.endswith(".dist-info/LICENSE") for n in names)


def test_h5netcdf_is_a_runtime_dependency():
    """The README's reader, xr.open_dataset(path, engine="h5netcdf"), needs no extra."""
    reqs = metadata.requires("grainstress") or []
    plain = [r for r in reqs if "extra ==" not in r]
    assert any(r.startswith("h5netcdf") for r in plain), plain


def test_licence_and_citation_agree_with_pyproject():
    import yaml

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"]["text"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["license"] == "MIT"
    paper = cff["preferred-citation"]
    assert (paper["doi"], paper["journal"], paper["volume"], paper["start"], paper["year"]) == \
        ("10.1103/PhysRevE.57.4441", "Physical Review E", 57, 4441, 1998)
    assert [a["family-names"] for a in paper["authors"]] == ["Claudin", "Bouchaud", "Cates", "Wittmer"]
