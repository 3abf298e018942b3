"""The version of grainstress and the git revision it runs from, for ``--version`` and provenance.

Both come from git.  setuptools-scm writes ``grainstress/_version.py`` (untracked) whenever the
package is built or installed: the version (``X.Y.Z`` on a release tag ``vX.Y.Z``, else
``X.Y.(Z+1).devN+g<commit>``), the commit (``scm_node``) and whether the tree was dirty.  A source
checkout asks git itself at run time, so an editable install reports the commit it runs now, not
the one it was installed at.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

try:
    from grainstress._version import __version__
    from grainstress._version import scm_dirty as _built_dirty
    from grainstress._version import scm_node as _built_node
except ImportError:          # a source tree that pip never built: no version file was written
    __version__, _built_node, _built_dirty = "0+unknown", None, False

UNKNOWN = "unknown"


def _checkout_root() -> Path | None:
    """The source checkout this package lies in (its parent holds ``pyproject.toml`` and ``.git``), or None
    for an installed copy (which may lie inside some other git repository, e.g. a virtualenv in a project)."""
    root = Path(__file__).resolve().parent.parent
    return root if (root / "pyproject.toml").is_file() and (root / ".git").exists() else None


def _git(root: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _live_revision(root: Path) -> str | None:
    head = _git(root, "rev-parse", "HEAD")
    if head is None:
        return None
    dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    return head + ("-dirty" if dirty else "")


def built_revision(node: str | None = None, dirty: bool | None = None, version: str | None = None) -> str:
    """The commit recorded at build time: ``scm_node`` without its "g" prefix (or the ``+g<hash>`` of a
    development version, for a wheel built from an sdist), ``-dirty`` appended for a dirty tree;
    ``"unknown"`` when the build saw no git."""
    node = _built_node if node is None else node
    dirty = _built_dirty if dirty is None else dirty
    version = __version__ if version is None else version
    if not node:
        m = re.search(r"\+g([0-9a-f]{7,40})", version)
        node = m and m.group(1)
    if not node:
        return UNKNOWN
    return node.removeprefix("g") + ("-dirty" if dirty else "")


def git_revision() -> str:
    """The git revision grainstress runs from: ``<commit>[-dirty]``, from git in a source checkout, else
    as recorded when the installed wheel was built; ``"unknown"`` only for a build made without git."""
    root = _checkout_root()
    live = _live_revision(root) if root is not None else None
    return live or built_revision()
