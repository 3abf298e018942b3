"""The scene schema as Markdown tables, generated from the pydantic models (for the docs site).

One table per TOML table of a scene (``[silo]``, ``[model]`` for each
``kind``, ``[model.q]`` for each ``family``, ...), each row a key with its
type, default and allowed range as validation enforces them, so the page
cannot drift from the code.  The docs build calls :func:`schema_markdown`
(``docs/hooks/pages.py``); a tagged union (``kind``, ``family``) gets one
table per variant.

>>> text = schema_markdown()
>>> "| `width` | integer | required | ≥ 2" in text
True
"""
from __future__ import annotations

import json
import re
from grainstress.scene.scene import Scene

_ROLE = re.compile(r":(?:mod|func|class|meth|attr|data):`~?([^`]+)`")


def schema_markdown(level: int = 2) -> str:
    """Markdown: a heading (at ``level``) and a key table for every TOML table of a scene."""
    schema = Scene.model_json_schema()
    defs = schema.get("$defs", {})
    out: list[str] = []
    _walk("", schema, defs, out, level, None, ())
    return "\n".join(out) + "\n"


def _walk(path: str, sch: dict, defs: dict, out: list, level: int, variant: str | None, seen: tuple) -> None:
    title = f"`[{path}]`" if path else "top level"
    if variant:
        title += f" with {variant}"
    out += [f"{'#' * level} {title}", ""]
    doc = _text(sch.get("description", ""), paragraphs=True)
    if doc and path:
        out += [doc, ""]
    out += ["| key | type | default | allowed | meaning |", "| --- | --- | --- | --- | --- |"]
    required = set(sch.get("required", ()))
    children = []
    for key, prop in sch.get("properties", {}).items():
        refs = _refs(prop)
        kind = "table" if refs else _type(prop)
        if refs and len(refs) > 1:
            kind = f"table, one of {len(refs)} (by `{_tag(prop) or 'kind'}`)"
        default = "required" if key in required else "see its table" if refs and "default" not in prop \
            else _default(prop)
        out.append(f"| `{key}` | {kind} | {default} | {_allowed(prop)} | {_text(prop.get('description', ''))} |")
        if refs:
            children.append((f"{path}.{key}" if path else key, refs, _tag(prop)))
    out.append("")
    for child, refs, tag in children:
        for ref in refs:
            if ref in seen:
                continue
            sub = defs[ref]
            const = sub.get("properties", {}).get(tag, {}).get("const") if tag else None
            _walk(child, sub, defs, out, level + (1 if path else 0), f'`{tag} = "{const}"`' if const else None,
                  seen + (ref,))


def _refs(prop: dict) -> list[str]:
    """The section models a property may hold (through ``$ref``, ``anyOf`` or ``oneOf``)."""
    found = []
    for p in [prop] + prop.get("anyOf", []) + prop.get("oneOf", []):
        if "$ref" in p:
            found.append(p["$ref"].rsplit("/", 1)[-1])
    return found


def _tag(prop: dict) -> str | None:
    return prop.get("discriminator", {}).get("propertyName")


def _type(prop: dict) -> str:
    if "const" in prop:
        return f"`{json.dumps(prop['const'])}`"
    options = [p for p in prop.get("anyOf", []) if p.get("type") != "null"]
    if options:
        return " or ".join(_type(p) for p in options)
    t = prop.get("type", "any")
    if t == "array":
        item = prop.get("items", {})
        return f"list of {_type(item) if item else 'values'}"
    return {"number": "number", "integer": "integer", "string": "string", "boolean": "boolean"}.get(t, str(t))


def _default(prop: dict) -> str:
    if "default" not in prop:
        return "–"
    d = prop["default"]
    return "absent" if d is None else f"`{json.dumps(d, ensure_ascii=False)}`"


def _allowed(prop: dict) -> str:
    bits = []
    for p in [prop] + [p for p in prop.get("anyOf", []) if p.get("type") != "null"]:
        if "enum" in p:
            bits.append("one of " + ", ".join(f"`{json.dumps(v)}`" for v in p["enum"]))
        for key, sign in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")):
            if key in p:
                bits.append(f"{sign} {_number(p[key])}")
        if "maxLength" in p:
            bits.append(f"at most {p['maxLength']} characters")
        if "pattern" in p:
            bits.append(f"matches `{p['pattern']}`")
    return ", ".join(bits) or "–"


def _number(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


def _text(s: str, paragraphs: bool = False) -> str:
    """A docstring as Markdown: reST roles become code spans; in a table cell, one line with no pipes."""
    s = _ROLE.sub(lambda m: f"`{m.group(1)}`", s or "")
    if paragraphs:
        return s.strip()
    return " ".join(s.split()).replace("|", "\\|")

