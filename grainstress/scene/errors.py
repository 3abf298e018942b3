"""Readable scene errors: one line per problem, naming the key path and the allowed range.

Messages stay short whatever the input: a value is shown by :func:`short_repr` (a 10 MB
description or a million depths print as their first few characters or entries and their length),
a line is cut at :data:`MAX_LINE` characters and a :class:`SceneError` prints its first
:data:`MAX_SHOWN` problems and how many more there are.
"""
from __future__ import annotations

import reprlib

from pydantic import ValidationError

from grainstress.models.registry import MODELS

MAX_LINE = 1000       # characters of one problem line
MAX_SHOWN = 20        # problems printed by str(SceneError); ``problems`` keeps them all

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxtuple = _REPR.maxset = 6
_REPR.maxdict = 4
_REPR.maxlevel = 2


def short_repr(v) -> str:
    """``repr(v)`` cut to a few dozen characters; long strings and lists also give their length."""
    text = _REPR.repr(v)
    if (isinstance(v, (str, bytes)) and len(v) > _REPR.maxstring) or \
            (isinstance(v, (list, tuple, dict)) and len(v) > _REPR.maxlist):
        text += f" (length {len(v)})"
    return text


def _cut(line: str) -> str:
    return line if len(line) <= MAX_LINE else line[:MAX_LINE - 1] + "…"

# pydantic error type -> message template over its ``ctx``
_TEMPLATES = {
    "greater_than_equal": "must be >= {ge}",
    "greater_than": "must be > {gt}",
    "less_than_equal": "must be <= {le}",
    "less_than": "must be < {lt}",
    "extra_forbidden": "unknown key (not allowed here)",
    "missing": "is required",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": "must be a string",
    "string_pattern_mismatch": "must match {pattern} (letters, digits, '_', '.', '-'; no path separators)",
    "string_too_long": "must be at most {max_length} characters",
    "literal_error": "must be one of {expected}",
    "union_tag_invalid": "unknown {discriminator} {tag!r}; allowed: {expected_tags}",
    "union_tag_not_found": "needs the key {discriminator}",
    "tuple_type": "must be a list",
    "model_type": "must be a table",
    "model_attributes_type": "must be a table",
}


class SceneError(ValueError):
    """A scene failed validation.  ``problems`` holds one ``key.path: message`` per problem."""

    def __init__(self, problems: list[str]):
        self.problems = [_cut(str(p)) for p in problems]
        shown = self.problems[:MAX_SHOWN]
        if len(self.problems) > MAX_SHOWN:
            shown.append(f"... and {len(self.problems) - MAX_SHOWN} more problems")
        super().__init__("invalid scene:\n  " + "\n  ".join(shown))


def _path(loc: tuple) -> str:
    # pydantic puts the tag of a tagged union into the location, right after the
    # field that holds the union ("model.q.q.bounded.q_max"); drop those tags so
    # that the path is the TOML key path ("model.q.q_max").
    parts, after_union = [], False
    for p in loc:
        if after_union and isinstance(p, str) and p in _TAGS:
            after_union = False
            continue
        parts.append(str(p))
        after_union = p in _UNION_FIELDS
    out = ""
    for p in parts:
        out += f"[{p}]" if p.isdigit() else (("." if out else "") + p)
    return out


_UNION_FIELDS = {"model", "q", "base", "overload"}
_TAGS = {"uniform", "power", "bounded", "binary", "fixed", "arching", "q", "none", "random", "point"}
# tensorial models (models/tensorial/scene.py): their kinds, coefficient fields and coefficient kinds
_UNION_FIELDS |= {"p", "eta", "eta_prime", "mu", "mu_prime"}
_TAGS |= {"constant", "side"}
_TAGS |= set(MODELS)          # every model.kind (grainstress.models.registry)


def format_validation_error(err: ValidationError) -> list[str]:
    """Turn a pydantic ``ValidationError`` into ``key.path: must ..., got X`` lines."""
    lines = []
    for e in err.errors(include_url=False):
        kind = e["type"]
        ctx = e.get("ctx", {}) or {}
        path = _path(tuple(e["loc"]))
        if kind in ("value_error", "assertion_error"):
            msg = str(ctx.get("error", e["msg"]))
            lines.append(msg if ":" in msg.split(" ")[0] else f"{path}: {msg}")
            continue
        template = _TEMPLATES.get(kind)
        msg = template.format(**ctx) if template else e["msg"]
        if kind not in ("missing", "extra_forbidden", "union_tag_not_found", "union_tag_invalid"):
            msg += f", got {short_repr(e.get('input'))}"
        lines.append(f"{path or '(scene)'}: {msg}")
    return lines
