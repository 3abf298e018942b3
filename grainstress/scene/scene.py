"""The scene: a validated, frozen, hashable description of one simulation.

Data flow: scene -> model -> kernel -> runner -> HDF5.  The scene is the
cache key of the specialised kernels, so it must be hashable.

>>> s = Scene.from_dict({"silo": {"width": 8, "height": 4},
...                      "ensemble": {"realisations": 10}})
>>> s.model.legs, s.model.q.family, s.run.precision
(2, 'uniform', 'float64')
>>> hash(s) == hash(Scene.from_toml_text(s.to_toml()))
True
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Optional

from pydantic import Field, ValidationError, model_validator

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib
import tomli_w

from grainstress.scene.base import Section
from grainstress.scene.errors import SceneError, format_validation_error
from grainstress.scene.sections import Ensemble, Load, Model, Observe, Pile, QModel, Run, Silo
from grainstress.models.tensorial.scene import tensorial_checks
from grainstress.models.characteristics.scene import characteristics_checks


class Scene(Section):
    """One simulation: geometry, physics, load, ensemble, observables, execution.

    Build it with :meth:`from_toml`, :meth:`from_toml_text` or :meth:`from_dict`;
    all raise :class:`SceneError` listing every problem as ``key.path: message``.
    """

    name: str = Field(default="scene", max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$",
                      description="also the default output file name, so no path separators")
    description: str = Field(default="", max_length=2000)
    silo: Silo
    model: Model = Field(default_factory=QModel)
    load: Load = Field(default_factory=Load)
    ensemble: Ensemble
    observe: Observe = Field(default_factory=Observe)
    run: Run = Field(default_factory=Run)
    pile: Optional[Pile] = None

    @model_validator(mode="before")
    @classmethod
    def _default_kind(cls, data: Any) -> Any:
        # ``kind`` selects the model; a [model] table without it means the q-model.
        if isinstance(data, dict) and isinstance(data.get("model"), dict) and "kind" not in data["model"]:
            data = {**data, "model": {"kind": "q", **data["model"]}}
        return data

    @model_validator(mode="after")
    def _check(self) -> "Scene":
        problems = list(_cross_checks(self))
        if problems:
            raise ValueError("\n".join(problems))
        return self

    # -- construction ------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scene":
        try:
            return cls.model_validate(data)
        except ValidationError as err:
            problems = []
            for line in format_validation_error(err):
                problems.extend(line.split("\n"))
            raise SceneError(problems) from None

    @classmethod
    def from_toml_text(cls, text: str) -> "Scene":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SceneError([f"(toml): malformed TOML: {err}"]) from None
        return cls.from_dict(data)

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        path = Path(path)
        if not path.is_file():
            raise SceneError([f"(file): no scene file at {path}"])
        return cls.from_toml_text(path.read_text())

    # -- output ------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return self.model_dump(mode="json", exclude_none=True)

    def to_toml(self) -> str:
        """The resolved scene (every default filled in) as TOML text."""
        return tomli_w.dumps(self.to_dict())

    def replace(self, **overrides: Any) -> "Scene":
        """A new scene with dotted-key overrides, e.g. ``replace(**{"run.backend": "numpy"})``."""
        data = self.to_dict()
        for dotted, value in overrides.items():
            node = data
            *head, last = dotted.replace("__", ".").split(".")
            for key in head:
                node = node.setdefault(key, {})
            node[last] = value
        return Scene.from_dict(data)

    # -- derived quantities ------------------------------------------------
    @property
    def response_source(self) -> int:
        r = self.observe.response
        if r is None or r.source is None:
            return self.silo.width // 2
        return r.source


def _cross_checks(s: Scene):
    """Constraints that involve more than one key."""
    W, H = s.silo.width, s.silo.height
    if s.model.kind == "q":
        N = s.model.legs
        q = s.model.q
        fams = [q] + ([q.base] if q.family == "arching" else [])
        for i, f in enumerate(fams):
            if f.family == "bounded" and f.q_max <= 1.0 / N:
                key = "model.q.q_max" if i == 0 else "model.q.base.q_max"
                yield f"{key}: must be > 1/N = {1.0 / N:.6g} for N = {N} legs, got {f.q_max!r}"
    elif s.model.kind == "characteristics":
        yield from characteristics_checks(s)
    else:
        yield from tensorial_checks(s)
    if s.run.rng != "philox4x32-10" and s.model.kind != "q":
        yield (f"run.rng: {s.run.rng!r} is offered for model.kind = 'q' only so far; "
               f"use 'philox4x32-10' for model.kind = {s.model.kind!r}")
    ov = s.load.overload
    if ov.kind == "point" and ov.column >= W:
        yield f"load.overload.column: must be in [0, {W - 1}] (silo.width = {W}), got {ov.column}"
    for i, d in enumerate(s.observe.depths):
        if not 1 <= d <= H:
            yield f"observe.depths[{i}]: must be in [1, {H}] (silo.height = {H}), got {d}"
    r = s.observe.response
    if r is not None:
        if r.source is not None and r.source >= W:
            yield f"observe.response.source: must be in [0, {W - 1}] (silo.width = {W}), got {r.source}"
        for i, d in enumerate(r.depths):
            if not 1 <= d <= H:
                yield f"observe.response.depths[{i}]: must be in [1, {H}] (silo.height = {H}), got {d}"
    c = s.observe.correlation
    if c is not None:
        if not s.observe.depths:
            yield "observe.correlation: needs observe.depths (the depths at which C(x) is measured)"
        if c.max_lag > W // 2:
            yield f"observe.correlation.max_lag: must be <= width/2 = {W // 2}, got {c.max_lag}"
    h = s.observe.histogram
    if h is not None:
        if not s.observe.depths:
            yield "observe.histogram: needs observe.depths (the depths at which P(w) is measured)"
        if s.load.grain_weight == 0.0 and _mean_overload(s) == 0.0:
            yield ("observe.histogram: the mean weight is zero (load.grain_weight = 0 and no mean "
                   "overload), so w/<w> is undefined")
    if s.observe.outflow and s.silo.boundary not in ("open", "absorbing"):
        yield (f"observe.outflow: needs silo.boundary = 'open' or 'absorbing' ({s.silo.boundary!r} sides lose "
               "nothing)")
    yield from _geometry_checks(s)
    if s.observe.fields and W * H * min(s.ensemble.realisations, 64) > 1 << 28:
        yield (f"observe.fields: storing full fields needs width*height*realisations <= 2^28 "
               f"(at most 64 realisations are stored), got {W}*{H}*{min(s.ensemble.realisations, 64)}")


def _geometry_checks(s: Scene):
    """Walls, sandpile and bias (section 2.5), within the lattice cone.

    Walls: q-model only.  Sandpile and pressure profile: the q-model and the
    lattice tensorial models (three-leg, de Gennes and presets), whose legs
    reach one column per row (a = 1 column), so a pile edge c >= 1 keeps every
    emission inside (stability already bounds the stress cone by the lattice
    cone); and the characteristics network, in physical units (x and t in a),
    whose undisordered cone is c0: a pile edge c >= c0 (models/characteristics/plan.py).
    """
    walls = s.silo.boundary in ("reflecting", "absorbing")
    lattice_tensorial = s.model.kind in ("three_leg", "de_gennes", "random_symmetric", "mu_model", "double_scalar")
    if s.model.kind != "q":
        if walls:
            yield (f"silo.boundary: {s.silo.boundary!r} walls are implemented for model.kind = 'q' only; "
                   "use 'periodic' or 'open'")
        if not (lattice_tensorial or s.model.kind == "characteristics"):
            if s.pile is not None:
                yield f"pile: the sandpile geometry is not implemented for model.kind = {s.model.kind!r}"
            if s.observe.pressure:
                yield f"observe.pressure: not implemented for model.kind = {s.model.kind!r}"
            return
    if s.observe.pressure and not s.observe.depths:
        yield "observe.pressure: needs observe.depths (the depths at which w(x) is recorded)"
    if s.model.kind == "characteristics":   # a generation spreads by a/2 over a depth tau0 = a/(2 c0)
        c0 = s.model.c0
        yield from _pile_checks(s, a=s.model.tau0, cone=c0,
                                why=f"the network's cone, c = 1/tan(phi) >= c0 = {c0:g}, the undisordered "
                                    "characteristics' speed")
        return
    if s.model.kind != "q":
        yield from _pile_checks(s, a=1.0)
        return
    b = s.model.bias
    if b is not None:
        if s.model.legs != 2:
            yield f"model.bias: Edwards' biased model is defined for legs = 2 (q± = (1 ± v)/2), got {s.model.legs}"
        if b.V0 + b.noise > 1.0:
            yield (f"model.bias: V0 + noise must be <= 1 so that every q stays in [0, 1], got "
                   f"{b.V0!r} + {b.noise!r} = {b.V0 + b.noise!r}")
        if s.model.q.family != "fixed":
            yield ("model.q: with model.bias the disorder is bias.noise; set model.q = { family = 'fixed' }, "
                   f"got {s.model.q.family!r}")
    yield from _pile_checks(s, a=(s.model.legs - 1) / 2.0)


def _pile_checks(s: Scene, a: float, cone: float = 1.0,
                 why: str = "the lattice cone, c = 1/tan(phi) >= 1 lattice unit per row"):
    """``a``: columns per unit of c per row (the lattice unit; the characteristics network: a/(2c0) per
    generation); ``cone``: the least edge speed c, in the units of c, and ``why`` what it is."""
    p = s.pile
    if p is None:
        return
    import math
    c = 1.0 / math.tan(math.radians(p.slope_deg))
    if c < cone:
        yield (f"pile.slope_deg: must be <= {math.degrees(math.atan(1.0 / cone)):.6g} ({why}), "
               f"got {p.slope_deg!r} (c = {c:.4g})")
    if s.silo.boundary != "periodic":
        yield f"silo.boundary: a pile sits in an unbounded periodic box; use 'periodic', got {s.silo.boundary!r}"
    centre = s.silo.width // 2 if p.center is None else p.center
    half = c * (s.silo.height - 1 + p.cap) * a
    if centre - half < 0 or centre + half > s.silo.width - 1:
        yield (f"silo.width: the pile's base spans columns {centre - half:.1f}..{centre + half:.1f}; the silo "
               f"must contain it (width >= {math.ceil(2 * half) + 2} centred), got width {s.silo.width}")


def _mean_overload(s: Scene) -> float:
    ov = s.load.overload
    return {"none": 0.0, "uniform": getattr(ov, "B0", 0.0), "random": getattr(ov, "mean", 0.0),
            "point": getattr(ov, "magnitude", 0.0) / s.silo.width}[ov.kind]


def nominal_mean(s: Scene, depth: int) -> float:
    """<w> at ``depth`` (1-based) for periodic sides: depth·w_g + mean overload per column."""
    return depth * s.load.grain_weight + _mean_overload(s)
