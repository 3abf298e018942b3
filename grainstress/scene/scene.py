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

from pathlib import Path
from typing import Any, Optional

from pydantic import Field, ValidationError, model_validator

import tomli_w

from grainstress.models.section import Section
from grainstress.scene.errors import SceneError, format_validation_error
from grainstress.scene.limits import limit_checks
from grainstress.scene.parsing import parse_toml, plain, read_scene_file, set_dotted
from grainstress.models import registry
from grainstress.models.registry import DEFAULT_KIND
from grainstress.models.geometry import mean_overload
from grainstress.scene.sections import Ensemble, Load, Model, Observe, Pile, Run, Silo


class Scene(Section):
    """One simulation: geometry, physics, load, ensemble, observables, execution.

    Build it with :meth:`from_toml`, :meth:`from_toml_text` or :meth:`from_dict`;
    all raise :class:`SceneError` listing every problem as ``key.path: message``.
    """

    name: str = Field(default="scene", max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$",
                      description="also the default output file name, so no path separators")
    description: str = Field(default="", max_length=2000)
    silo: Silo
    model: Model = Field(default_factory=lambda: registry.entry(DEFAULT_KIND).sections[0]())
    load: Load = Field(default_factory=Load)
    ensemble: Ensemble
    observe: Observe = Field(default_factory=Observe)
    run: Run = Field(default_factory=Run)
    pile: Optional[Pile] = None

    @model_validator(mode="before")
    @classmethod
    def _default_kind(cls, data: Any) -> Any:
        # ``kind`` selects the model; a [model] table without it means the default kind (the q-model).
        if isinstance(data, dict) and isinstance(data.get("model"), dict) and "kind" not in data["model"]:
            data = {**data, "model": {"kind": DEFAULT_KIND, **data["model"]}}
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
        """Validate ``data`` strictly: no string, boolean or float is taken for an integer, no string or
        boolean for a number (an integer is taken for a float), and every list becomes a tuple first
        (:func:`grainstress.scene.parsing.plain`)."""
        if not isinstance(data, dict):
            raise SceneError([f"(scene): must be a table, got {type(data).__name__}"])
        data = plain(data)
        try:
            return cls.model_validate(data, strict=True)
        except ValidationError as err:
            problems = []
            for line in format_validation_error(err):
                problems.extend(line.split("\n"))
            raise SceneError(problems) from None
        except RecursionError:
            raise SceneError(["(scene): nested too deeply"]) from None

    @classmethod
    def from_toml_text(cls, text: str) -> "Scene":
        return cls.from_dict(parse_toml(text))

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        return cls.from_toml_text(read_scene_file(path))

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
            set_dotted(data, dotted, value)
        return Scene.from_dict(data)

    # -- derived quantities ------------------------------------------------
    @property
    def response_source(self) -> int:
        r = self.observe.response
        if r is None or r.source is None:
            return self.silo.width // 2
        return r.source


def _cross_checks(s: Scene):
    """Constraints that involve more than one key: those every model shares, then the model's own
    (its entry's ``checks`` in :mod:`grainstress.models.registry`)."""
    W, H = s.silo.width, s.silo.height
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
        if r.source_y is not None:
            if not registry.entry(s.model.kind).layers:
                yield (f"observe.response.source_y: only 2+1-D models (model.kind = {', '.join(registry.LAYERED)}) "
                       f"have a y coordinate; model.kind = {s.model.kind!r} has 2D rows")
            elif r.source_y >= W:
                yield f"observe.response.source_y: must be in [0, {W - 1}] (silo.width = {W}), got {r.source_y}"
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
        if s.load.grain_weight == 0.0 and mean_overload(s) == 0.0:
            yield ("observe.histogram: the mean weight is zero (load.grain_weight = 0 and no mean "
                   "overload), so w/<w> is undefined")
    if s.observe.outflow and s.silo.boundary not in ("open", "absorbing"):
        yield (f"observe.outflow: needs silo.boundary = 'open' or 'absorbing' ({s.silo.boundary!r} sides lose "
               "nothing)")
    if s.observe.pressure and not s.observe.depths:
        yield "observe.pressure: needs observe.depths (the depths at which w(x) is recorded)"
    if s.observe.fields and W * H * min(s.ensemble.realisations, 64) > 1 << 28:
        yield (f"observe.fields: storing full fields needs width*height*realisations <= 2^28 "
               f"(at most 64 realisations are stored), got {W}*{H}*{min(s.ensemble.realisations, 64)}")
    yield from limit_checks(s)
    yield from registry.scene_checks(s)


def nominal_mean(s: Scene, depth: int) -> float:
    """<w> at ``depth`` (1-based) for periodic sides: depth·w_g + mean overload per column."""
    return depth * s.load.grain_weight + mean_overload(s)
