"""The grid of a parameter sweep: swept scene keys, their values, and the scene at every point.

A sweep axis is one dotted scene key (``model.p.p_max``) and the values it
takes, written ``KEY=START:STOP:N`` (N evenly spaced values, both ends
included) or ``KEY=[a, b, ...]`` (TOML values: numbers, strings, booleans).
The grid is the outer product of the axes in the order given, the last axis
varying fastest; every point's scene is built and validated before anything
runs, so a bad value fails at once with the scene's own message.

>>> parse_vary("model.p.p_max=0.1:1.0:10").values
(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
>>> parse_vary("silo.width=[16, 32]")
Axis(key='silo.width', values=(16, 32))
>>> parse_vary("model.q.family=[uniform, binary]").values
('uniform', 'binary')
"""
from __future__ import annotations

import itertools
import re
import sys
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from grainstress.scene import Scene, SceneError

FORMS = "KEY=START:STOP:N (N >= 2 evenly spaced values, ends included) or KEY=[a, b, ...]"
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)+$")
SIGNIFICANT = 12   # range values are rounded to 12 significant digits: 0.1:1.0:10 gives 0.3, not 0.30000000000000004


class SweepError(ValueError):
    """A sweep specification or a sweep file is invalid; the message is one line naming the key."""


@dataclass(frozen=True)
class Axis:
    """One swept scene key and its values (numbers, strings or booleans, all of one kind)."""

    key: str
    values: tuple


def parse_vary(spec: str) -> Axis:
    """An axis from the command line's ``--vary KEY=START:STOP:N`` or ``--vary KEY=[a, b, ...]``."""
    if "=" not in spec:
        raise SweepError(f"--vary {spec!r}: expected {FORMS}, e.g. model.p.p_max=0.1:1.0:10")
    key, text = (s.strip() for s in spec.split("=", 1))
    return make_axis(key, text)


def make_axis(key: str, values: Any) -> Axis:
    """An axis from a key and either a spec string (``"0.1:1.0:10"``, ``"[a, b]"``) or a sequence."""
    if not _KEY.match(key):
        raise SweepError(f"--vary {key!r}: KEY must be a dotted scene key such as model.p.p_max "
                         f"(expected {FORMS})")
    if isinstance(values, str):
        text = values.strip()
        if text.startswith("["):
            values = _parse_list(key, text)
        elif text.count(":") == 2:
            values = _parse_range(key, text)
        else:
            raise SweepError(f"--vary {key}: expected {FORMS}, got {text!r}")
    elif isinstance(values, (np.ndarray, list, tuple, range)):
        values = [v.item() if isinstance(v, np.generic) else v for v in np.asarray(values, dtype=object).ravel()]
    else:
        raise SweepError(f"--vary {key}: expected a spec string ({FORMS}) or a list of values, "
                         f"got {type(values).__name__}")
    return Axis(key, _check_values(key, list(values)))


def _parse_range(key: str, text: str) -> list:
    start_s, stop_s, n_s = (s.strip() for s in text.split(":"))
    try:
        start, stop = float(start_s), float(stop_s)
    except ValueError:
        raise SweepError(f"--vary {key}: START and STOP must be numbers in START:STOP:N, got {text!r}") from None
    if not re.fullmatch(r"[0-9]+", n_s) or int(n_s) < 2:
        raise SweepError(f"--vary {key}: N must be an integer >= 2 in START:STOP:N, got {n_s!r}")
    grid = np.linspace(start, stop, int(n_s))
    if _is_int(start_s) and _is_int(stop_s) and np.all(grid == np.round(grid)):
        return [int(v) for v in np.round(grid)]
    return [float(f"{v:.{SIGNIFICANT}g}") for v in grid]


def _is_int(s: str) -> bool:
    return re.fullmatch(r"[+-]?[0-9]+", s) is not None


def _parse_list(key: str, text: str) -> list:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        pass
    if not text.endswith("]"):
        raise SweepError(f"--vary {key}: a list must end with ']', got {text!r} (expected {FORMS})")
    out = []
    for item in (s.strip() for s in text[1:-1].split(",")):
        try:
            out.append(tomllib.loads(f"v = {item}")["v"])
        except tomllib.TOMLDecodeError:
            out.append(item)          # a bare word is a string, as --set reads it
    return out


def _check_values(key: str, values: list) -> tuple:
    if not values or any(v == "" for v in values):
        raise SweepError(f"--vary {key}: needs at least one value, and no empty ones (expected {FORMS})")
    kinds = {"boolean" if isinstance(v, bool) else "number" if isinstance(v, (int, float)) else
             "string" if isinstance(v, str) else "other" for v in values}
    if "other" in kinds:
        bad = next(v for v in values if not isinstance(v, (bool, int, float, str)))
        raise SweepError(f"--vary {key}: values must be numbers, strings or booleans, got {bad!r}")
    if len(kinds) > 1:
        raise SweepError(f"--vary {key}: values must be all numbers, all strings or all booleans, "
                         f"got {', '.join(sorted(kinds))}")
    if kinds == {"number"} and any(isinstance(v, float) for v in values):
        values = [float(v) for v in values]     # one coordinate dtype; the scene coerces alike
    if kinds == {"number"} and not all(np.isfinite(values)):
        raise SweepError(f"--vary {key}: values must be finite, got {values}")
    if len(set(values)) != len(values):
        raise SweepError(f"--vary {key}: values must be distinct, got {values}")
    return tuple(values)


def make_axes(vary: Mapping[str, Any] | Iterable[Axis]) -> list[Axis]:
    """Axes from ``{key: spec or values}`` (Python) or from :class:`Axis` objects (the CLI's)."""
    items = vary.items() if isinstance(vary, Mapping) else [(a.key, a.values) for a in vary]
    axes, seen = [], set()
    for key, values in items:
        axis = values if isinstance(values, Axis) else make_axis(key, values)
        if axis.key in seen:
            raise SweepError(f"--vary {axis.key}: given twice (one axis per key)")
        seen.add(axis.key)
        axes.append(axis)
    if not axes:
        raise SweepError(f"sweep: needs at least one --vary {FORMS}")
    return axes


def grid(scene: Scene, axes: list[Axis]) -> list[tuple[tuple, Scene]]:
    """Every point of the outer product (last axis fastest) as ``(values, scene)``, all validated."""
    base = scene.to_dict()
    for axis in axes:
        _check_path(base, axis.key)
    points = []
    for values in itertools.product(*(a.values for a in axes)):
        change = {a.key: v for a, v in zip(axes, values)}
        try:
            points.append((values, scene.replace(**change)))
        except SceneError as err:
            where = ", ".join(f"{k}={v}" for k, v in change.items())
            raise SweepError(f"--vary {where}: {'; '.join(err.problems)}") from None
    return points


def _check_path(data: dict, key: str) -> None:
    """Each table on the way to ``key`` must be a table in the scene (``model.p.p_max`` needs a table ``model.p``)."""
    node, walked = data, []
    for part in key.split(".")[:-1]:
        walked.append(part)
        node = node.get(part, {}) if isinstance(node, dict) else node
        if not isinstance(node, dict):
            raise SweepError(f"--vary {key}: {'.'.join(walked)} is {node!r} in this scene, not a table, "
                             f"so it has no key {key.split('.')[len(walked)]!r}")
