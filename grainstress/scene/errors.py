"""Readable scene errors: one line per problem, naming the key path and the allowed range."""
from __future__ import annotations

from pydantic import ValidationError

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
        self.problems = list(problems)
        super().__init__("invalid scene:\n  " + "\n  ".join(self.problems))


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
_TAGS |= {"three_leg", "de_gennes", "random_symmetric", "mu_model", "double_scalar", "constant", "side"}
_TAGS |= {"characteristics"}  # models/characteristics/scene.py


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
            msg += f", got {e.get('input')!r}"
        lines.append(f"{path or '(scene)'}: {msg}")
    return lines
