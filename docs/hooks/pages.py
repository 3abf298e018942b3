"""MkDocs hook: the pages whose text lives elsewhere in the repository, generated at build time.

So that the site cannot drift from its sources, these pages are not copies:

* ``scenes/schema.md`` from the pydantic models (:func:`grainstress.scene.schema.schema_markdown`);
* ``index.md``, ``cli.md``, ``scenes/index.md``, ``results.md``, ``performance.md`` from
  sections of ``README.md`` (by their ``##`` headings);
* ``theory.md`` from ``grainstress/theory/NOTES.md``, ``equations.md`` (LaTeX label -> published
  equation number) from ``grainstress/paper/EQUATIONS.md``; ``contributing.md`` (the code layout,
  the import rules, how to add a model) from ``CONTRIBUTING.md``;
* ``tutorials/NAME.md`` from each notebook ``docs/tutorials/NAME.ipynb`` (its
  Markdown cells and code cells, no outputs; the notebook itself is copied
  beside it for download).

Relative links in imported text are rewritten: a target inside ``docs/``
becomes a link relative to the generated page, any other repository path
becomes its name in code (the site has no copy of it).  A README section
that is missing fails the build with its name.
"""
from __future__ import annotations

import json
import posixpath
import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"

# page -> (source, README ## sections or None for the whole file, a title to put first or None)
IMPORTED = {
    "index.md": ("README.md", ["", "Quick start", "Python API", "Documentation", "Tests"], None),
    "cli.md": ("README.md", ["Command line", "Many cores, machines and GPUs (Dask)"], "# Command line"),
    "scenes/index.md": ("README.md", ["Scenes"], "# Writing a scene"),
    "results.md": ("README.md", ["Results files"], "# Results files"),
    "performance.md": ("README.md", ["Backends", "Benchmarks"], "# Backends and performance"),
    "theory.md": ("grainstress/theory/NOTES.md", None, None),
    "equations.md": ("grainstress/paper/EQUATIONS.md", None, None),
    "contributing.md": ("CONTRIBUTING.md", None, None),
}
_LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")


def on_files(files, config):
    from grainstress.scene.schema import schema_markdown

    pages = {"scenes/schema.md": _schema_page(schema_markdown)}
    for page, (source, sections, title) in IMPORTED.items():
        text = (ROOT / source).read_text(encoding="utf-8")
        if sections is not None:
            text = "\n\n".join(_section(text, s, source) for s in sections)
        if title:
            text = f"{title}\n\n{text}"
        pages[page] = _relink(text, source, page)
    for nb in sorted((DOCS / "tutorials").glob("*.ipynb")):
        page = f"tutorials/{nb.stem}.md"
        pages[page] = _notebook_page(nb)
    for page, text in pages.items():
        if files.get_file_from_path(page) is not None:
            files.remove(files.get_file_from_path(page))
        files.append(File.generated(config, page, content=text))
    return files


def _schema_page(schema_markdown) -> str:
    return ("# Scene schema\n\nEvery key of a scene file, generated from the validation models "
            "(`grainstress/scene/schema.py`): type, default and the range that validation enforces. "
            "A key outside its range is refused with a one-line error naming it. How to write a scene, "
            "with examples: [Writing a scene](index.md).\n\n" + schema_markdown(level=2))


def _section(text: str, name: str, source: str) -> str:
    """The ``## name`` section of ``text`` with its subsections; ``""``: the text before the first ``##``."""
    lines = text.splitlines()
    heads = [i for i, line in enumerate(lines) if line.startswith("## ")]
    if name == "":
        return "\n".join(lines[:heads[0]] if heads else lines).strip()
    for k, i in enumerate(heads):
        if lines[i][3:].strip() == name:
            end = heads[k + 1] if k + 1 < len(heads) else len(lines)
            return "\n".join(lines[i:end]).strip()
    raise ValueError(f"docs: {source} has no section '## {name}' (docs/hooks/pages.py imports it)")


def _relink(text: str, source: str, page: str) -> str:
    """Rewrite relative links of ``source`` (a repository path) for the generated ``page``."""
    src_dir = posixpath.dirname(source)
    page_dir = posixpath.dirname(page)

    def fix(m):
        bang, label, target = m.groups()
        if re.match(r"^[a-z]+:|^#|^/", target):
            return m.group(0)
        path, _, anchor = target.partition("#")
        repo_path = posixpath.normpath(posixpath.join(src_dir, path))
        for doc_page, (doc_source, _, _) in IMPORTED.items():
            if repo_path == doc_source and (doc_page == "index.md" or doc_source != "README.md"):
                return f"{bang}[{label}]({posixpath.relpath(doc_page, page_dir or '.')}{'#' + anchor if anchor else ''})"
        if repo_path.startswith("docs/") and (ROOT / repo_path).exists():
            rel = posixpath.relpath(repo_path[len("docs/"):], page_dir or ".")
            return f"{bang}[{label}]({rel}{'#' + anchor if anchor else ''})"
        return f"{label} (`{repo_path}`)" if label and label != repo_path else f"`{repo_path}`"

    return _LINK.sub(fix, text)


def _notebook_page(path: Path) -> str:
    """A notebook as Markdown: its Markdown cells, its code cells fenced; a download link first."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    out = []
    for cell in nb["cells"]:
        src = "".join(cell["source"]).rstrip()
        if cell["cell_type"] == "markdown":
            out.append(src)
        elif cell["cell_type"] == "code" and src:
            out.append(f"```python\n{src}\n```")
    if out and out[0].startswith("# "):
        title, _, rest = out[0].partition("\n")
        out[0] = title + f"\n\n[Download the notebook]({path.name}) (executed in CI by nbmake)\n" + rest
    return "\n\n".join(out) + "\n"
