"""Griffe extension for the API reference: the package's reST-flavoured docstrings as Markdown.

The docstrings are written for ``help()`` and doctest: ``:mod:`x``` roles
and bare ``>>>`` examples.  Markdown would render ``>>>`` lines as nested
block quotes, so each doctest block is fenced as ``pycon`` and each role
becomes a code span.  Only the rendered text changes; the source does not.
"""
from __future__ import annotations

import re

import griffe

_ROLE = re.compile(r":(?:mod|func|class|meth|attr|data|exc):`~?([^`]+)`")


def rest_to_markdown(text: str) -> str:
    """``text`` with reST roles as code spans, doctest blocks fenced as ``pycon``, and a line that
    starts with ``>`` but is no doctest (a wrapped ``s > 0``) escaped so it is not a block quote."""
    text = _ROLE.sub(lambda m: f"`{m.group(1)}`", text)
    out, block = [], []
    for line in text.splitlines() + [""]:
        stripped = line.strip()
        if stripped.startswith(">>>") or (block and stripped):
            block.append(line)
            continue
        if block:
            indent = len(block[0]) - len(block[0].lstrip())
            out += ["```pycon"] + [b[indent:] for b in block] + ["```"]
            block = []
        # a wrapped line that happens to start with ">" ("s > 0") is text, not a block quote
        out.append(line.replace(">", "\\>", 1) if stripped.startswith(">") else line)
    return "\n".join(out[:-1])


class RestToMarkdown(griffe.Extension):
    """Rewrite every docstring once it is loaded."""

    def on_instance(self, *, obj, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rest_to_markdown(obj.docstring.value)
