"""Reading scene input safely: files, TOML text, plain data and dotted overrides.

Everything a user hands in (a file that may be binary or huge, TOML nested
100 000 deep, a Python dict with NumPy scalars, ``--set silo.width.x=1``)
passes through here before pydantic sees it, so that bad input always ends
in a :class:`~grainstress.scene.errors.SceneError` naming the key, never in
a traceback.  :func:`plain` also prepares the data for pydantic's strict
mode (:meth:`grainstress.scene.Scene.from_dict` validates with
``strict=True``): TOML arrays become tuples (strict mode accepts only
tuples for the scenes' hashable tuple fields), NumPy scalars become Python
numbers, and NaN or infinite numbers are refused.
"""
from __future__ import annotations

import math
import re
import struct
import sys
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from grainstress.scene.errors import SceneError, short_repr

MAX_SCENE_BYTES = 1 << 16
"""A scene file (or TOML text) is at most 64 KiB (the built-in ones hold under 2 KiB; descriptions
are capped at 2000 characters): the pure-Python TOML parser takes about 0.3 s for that much."""
MAX_NESTING = 16
"""Tables and arrays nested deeper than this are refused (a scene nests at most 4 levels deep)."""
MAX_LIST = 1 << 16
"""No list in a scene holds more entries than this (depth lists are the longest)."""

_KEY = re.compile(r"^[A-Za-z0-9_]+$")


def read_scene_file(path: str | Path) -> str:
    """The text of a scene file: UTF-8, no NUL bytes, at most :data:`MAX_SCENE_BYTES`."""
    path = Path(path)
    if not path.is_file():
        raise SceneError([f"(file): no scene file at {path}"])
    try:
        size = path.stat().st_size
        if size > MAX_SCENE_BYTES:
            raise SceneError([f"(file): {path} is {size} bytes; a scene file is at most {MAX_SCENE_BYTES} bytes"])
        data = path.read_bytes()
    except OSError as err:
        raise SceneError([f"(file): cannot read {path}: {err.strerror or err}"]) from None
    return decode(data, str(path))


def decode(data: bytes, where: str) -> str:
    """``data`` as text, or a SceneError saying why it is not a TOML file."""
    nul = data.find(b"\0")
    if nul >= 0:
        raise SceneError([f"(file): {where} is not a text file (a NUL byte at offset {nul})"])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SceneError([f"(file): {where} is not UTF-8 text (byte 0x{data[err.start]:02x} at offset "
                          f"{err.start})"]) from None


def parse_toml(text: str) -> dict:
    """The TOML ``text`` as a dict; malformed, oversized or too deeply nested text is a SceneError."""
    if not isinstance(text, str):
        raise SceneError([f"(toml): scene text must be a string, got {type(text).__name__}"])
    if len(text) > MAX_SCENE_BYTES:
        raise SceneError([f"(toml): {len(text)} characters; a scene is at most {MAX_SCENE_BYTES}"])
    try:
        return tomllib.loads(text, parse_float=exact_float)
    except tomllib.TOMLDecodeError as err:
        raise SceneError([f"(toml): malformed TOML: {err}"]) from None
    except RecursionError:
        raise SceneError([f"(toml): tables or arrays nested too deeply (a scene nests at most "
                          f"{MAX_NESTING} levels)"]) from None


_SMALLEST_SUBNORMAL = Decimal(2) ** -1074


def exact_float(text: str) -> float:
    """The float64 nearest the TOML float literal ``text``, subnormals included, whatever the CPU's mode.

    ``float(text)`` rounds a subnormal literal (``1e-320``) to 0.0 in a process whose CPU runs with
    flush-to-zero, as Taichi's CPU backend leaves it after ``ti.init``; the scene would then read a tiny
    load as an absent one and run without it. A literal that parses to zero but is not zero is therefore
    rebuilt from its decimal value by integer arithmetic and the bits of the float64 (no floating-point
    operation touches it), so that :mod:`grainstress.scene.limits` sees it and refuses it by name.
    """
    value = float(text)
    if value != 0.0 or math.isnan(value):
        return value
    exact = Decimal(text.replace("_", ""))
    if exact == 0:
        return value
    # the subnormal's integer significand m, value = m * 2**-1074 (round half to even, as float() does)
    m = int((abs(exact) / _SMALLEST_SUBNORMAL).to_integral_value())
    bits = min(m, (1 << 52) - 1) | ((1 << 63) if exact < 0 else 0)
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def plain(data: Any, path: str = "", depth: int = 0) -> Any:
    """``data`` as strict validation wants it: tuples for lists, Python numbers for NumPy scalars.

    Raises a SceneError naming the key for NaN or infinite numbers, lists longer than
    :data:`MAX_LIST` and nesting deeper than :data:`MAX_NESTING`.
    """
    if depth > MAX_NESTING:
        raise SceneError([f"{path or '(scene)'}: nested more than {MAX_NESTING} levels deep"])
    if isinstance(data, dict):
        return {k: plain(v, _join(path, k), depth + 1) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        if len(data) > MAX_LIST:
            raise SceneError([f"{path or '(scene)'}: at most {MAX_LIST} entries, got {len(data)}"])
        # ints, strings and booleans pass as they are (no key path built for each)
        return tuple(v if type(v) in (int, str, bool) else plain(v, f"{path}[{i}]", depth + 1)
                     for i, v in enumerate(data))
    if isinstance(data, np.generic):
        data = data.item()
    if isinstance(data, float) and not math.isfinite(data):
        raise SceneError([f"{path or '(scene)'}: must be a finite number, got {data!r}"])
    return data


def set_dotted(data: dict, dotted: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for the key ``a.b.c`` (``a__b__c`` also works)."""
    parts = dotted.replace("__", ".").split(".")
    if not all(_KEY.match(p) for p in parts):
        raise SceneError([f"{short_repr(dotted)}: not a scene key (dotted names of letters, digits and '_', "
                          f"e.g. silo.width)"])
    node = data
    for i, key in enumerate(parts[:-1]):
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            raise SceneError([f"{dotted}: {'.'.join(parts[:i + 1])} holds a value ({short_repr(node)}), "
                              f"not a table, so it has no key {parts[i + 1]!r}"])
    node[parts[-1]] = value


def _join(path: str, key) -> str:
    return f"{path}.{key}" if path else str(key)
