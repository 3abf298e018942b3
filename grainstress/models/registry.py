"""The model registry: one table from ``model.kind`` to everything grainstress knows about a model.

A model lives in one folder, ``grainstress/models/<model>/`` (its scene section, plan, formulae and
kernels per backend).  This table is the only place that maps a kind to that folder; nothing else
in grainstress branches on ``model.kind``.  Every field but the section is a ``"module:attribute"``
string, imported on first use, so that reading the table never imports a backend (a Dask client
never initialises CUDA, and the scene never imports a kernel).

Fields of a :class:`ModelEntry`:

* ``section``: the pydantic scene section(s) of the kind (``[model]`` table), imported eagerly:
  the scene's discriminated union is built from them;
* ``checks``: ``checks(scene) -> iterator of "key: message"``, the cross-checks that involve the
  model and other sections (run at validation, after every section has validated on its own);
* ``planner``: ``plan_from_scene(scene) -> plan``, the frozen, hashable kernel plan;
* ``kernels``: backend name -> kernel class, each specialised on a plan (``cls(plan)`` for NumPy,
  ``cls(plan, device=...)`` for the others);
* ``variables``: ``variables(state, plan) -> {name: (dims, values, attrs)}``, result variables
  derived from the merged statistics (or ``None``);
* ``compare``: ``comparisons(results) -> list[Comparison]``, the closed forms of the theory that
  apply to a results file of this model (or ``None``: only the model-independent ones);
* ``curves``: ``curves(results, what) -> list[Curve]`` (:class:`grainstress.theory.curve.Curve`), the
  theory curves that the figures of :mod:`grainstress.plot` draw beside observable ``what`` (or ``None``);
* ``layers``: the model's rows are W × W layers (a 2+1-D model: ``observe.response.source_y``
  applies, and its plan's ``row_sites`` is W²); False for the 2D models.

Adding a model is one new folder and one entry in :data:`MODELS`.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable

from grainstress.backends.select import choose
from grainstress.models.characteristics.scene import Characteristics
from grainstress.models.q.scene import QModel
from grainstress.models.q3d.scene import Q3Model
from grainstress.models.tensorial.scene import DeGennes, DoubleScalar, MuModel, RandomSymmetric, ThreeLeg
from grainstress.models.tensorial3d.scene import RandomSymmetric3D, ThreeLeg3D


def load(path: str) -> Any:
    """The attribute named by ``"package.module:attribute"``, imported on first use."""
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class ModelEntry:
    """What the registry knows of one model folder (see the module docstring for each field)."""

    name: str                                   # the folder, grainstress/models/<name>
    sections: tuple                             # scene section classes, one per kind served
    checks: str
    planner: str
    kernels: dict[str, str] = field(default_factory=dict)
    variables: str | None = None
    compare: str | None = None
    curves: str | None = None
    layers: bool = False
    # optional effects of the plan (``plan.features()``), the scene key that asks for each, and the
    # backends that implement each: a scene with an effect a backend lacks is refused on it
    feature_keys: dict[str, str] = field(default_factory=dict)
    features: dict[str, set] = field(default_factory=dict)

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(s.model_fields["kind"].default for s in self.sections)

    def backends(self) -> tuple[str, ...]:
        return tuple(self.kernels)


_Q = ModelEntry(
    name="q", sections=(QModel,),
    checks="grainstress.models.q.scene:q_checks",
    planner="grainstress.models.q.plan:plan_from_scene",
    kernels={"numpy": "grainstress.models.q.numpy:QKernel",
             "warp": "grainstress.models.q.warp.kernel:QKernel",
             "taichi": "grainstress.models.q.taichi.kernel:QKernel"},
    compare="grainstress.models.q.compare:comparisons",
    curves="grainstress.models.q.curves:curves",
    feature_keys={"reflecting walls": "silo.boundary = 'reflecting'", "sandpile": "pile",
                  "Edwards bias": "model.bias", "pressure profile": "observe.pressure"},
    # Warp: SWEEP and ROWS (models/q/warp/features.py; REG plans have none); Taichi: sweep and rows
    features={"numpy": {"reflecting walls", "sandpile", "Edwards bias", "pressure profile"},
              "warp": {"reflecting walls", "sandpile", "Edwards bias", "pressure profile"},
              "taichi": {"reflecting walls", "sandpile", "Edwards bias", "pressure profile"}},
)
_TENSORIAL = ModelEntry(
    name="tensorial", sections=(ThreeLeg, DeGennes, RandomSymmetric, MuModel, DoubleScalar),
    checks="grainstress.models.tensorial.scene:tensorial_checks",
    planner="grainstress.models.tensorial.plan:plan_from_scene",
    kernels={"numpy": "grainstress.models.tensorial.numpy:TKernel",
             "warp": "grainstress.models.tensorial.warp.kernel:TKernel",
             "taichi": "grainstress.models.tensorial.taichi.kernel:TKernel"},
    variables="grainstress.models.tensorial.variables:derived_variables",
    compare="grainstress.models.tensorial.compare:comparisons",
    # the band-limited noise (issue 17, part 2: a measurement of eq. coeff1): NumPy, Warp (its three
    # schemes, models/tensorial/warp/band.py) and Taichi (both designs, models/tensorial/taichi/physics.py)
    feature_keys={"band-limited noise": "distribution = 'band'"},
    features={"numpy": {"band-limited noise"}, "warp": {"band-limited noise"}, "taichi": {"band-limited noise"}},
)
_CHARACTERISTICS = ModelEntry(
    name="characteristics", sections=(Characteristics,),
    checks="grainstress.models.characteristics.scene:characteristics_checks",
    planner="grainstress.models.characteristics.plan:plan_from_scene",
    kernels={"numpy": "grainstress.models.characteristics.numpy:CKernel",
             "warp": "grainstress.models.characteristics.warp.kernel:CKernel"},
    variables="grainstress.models.characteristics.variables:derived_variables",
    compare="grainstress.models.characteristics.compare:comparisons",
)

_Q3D = ModelEntry(
    name="q3d", sections=(Q3Model,), layers=True,
    checks="grainstress.models.q3d.scene:q3_checks",
    planner="grainstress.models.q3d.plan:plan_from_scene",
    kernels={"numpy": "grainstress.models.q3d.numpy:Q3Kernel",
             "warp": "grainstress.models.q3d.warp.kernel:Q3Kernel",
             "taichi": "grainstress.models.q3d.taichi.kernel:Q3Kernel"},
    variables="grainstress.models.q3d.variables:derived_variables",
    compare="grainstress.models.q3d.compare:comparisons",
    curves="grainstress.models.q3d.curves:curves",
    # the Warp kernel keeps every Philox block inside one strip: a layer width that splits a block
    # (models/q3d/warp/kernels.py) runs on the others
    feature_keys={"ragged Philox blocks": "silo.width not a multiple of 4 (float32) or 2 (float64)"},
    features={"numpy": {"ragged Philox blocks"}, "warp": set(), "taichi": {"ragged Philox blocks"}},
)

_TENSORIAL3D = ModelEntry(
    name="tensorial3d", sections=(ThreeLeg3D, RandomSymmetric3D), layers=True,
    checks="grainstress.models.tensorial3d.scene:tensorial3d_checks",
    planner="grainstress.models.tensorial3d.plan:plan_from_scene",
    kernels={"numpy": "grainstress.models.tensorial3d.numpy:T3Kernel",
             "warp": "grainstress.models.tensorial3d.warp.kernel:T3Kernel",
             "taichi": "grainstress.models.tensorial3d.taichi.kernel:T3Kernel"},
    variables="grainstress.models.tensorial3d.variables:derived_variables",
    compare="grainstress.models.tensorial3d.compare:comparisons",
)

DEFAULT_KIND = "q"
"""The kind of a `[model]` table that names none (and of a scene without one)."""

ENTRIES: tuple[ModelEntry, ...] = (_Q, _TENSORIAL, _CHARACTERISTICS, _Q3D, _TENSORIAL3D)
MODELS: dict[str, ModelEntry] = {kind: e for e in ENTRIES for kind in e.kinds}
"""``model.kind`` -> its :class:`ModelEntry`."""
LAYERED: tuple[str, ...] = tuple(kind for kind, e in MODELS.items() if e.layers)
"""The kinds of the 2+1-D models (rows are W × W layers)."""

SECTIONS: tuple = tuple(s for e in ENTRIES for s in e.sections)
"""Every model's scene section, for the scene's ``[model]`` union (discriminated by ``kind``)."""


def entry(kind: str) -> ModelEntry:
    try:
        return MODELS[kind]
    except KeyError:
        raise ValueError(f"model.kind: must be one of {', '.join(MODELS)}, got {kind!r}") from None


def plan_from_scene(scene):
    """The kernel plan of ``scene``'s model (frozen and hashable: kernels are cached on it)."""
    return _planner(scene.model.kind)(scene)


def scene_checks(scene):
    """The model's cross-checks of ``scene`` (``key: message`` lines)."""
    return _loaded(entry(scene.model.kind).checks)(scene)


def resolve(scene) -> tuple[str, str]:
    """(backend, device) for ``run.backend``/``run.device``, resolving ``auto``.

    A backend qualifies when the model has a kernel on it and that kernel implements every optional
    effect of the scene's plan (``plan.features()``).
    """
    e = entry(scene.model.kind)
    available = dict(e.kernels)
    feats = plan_from_scene(scene).features() if e.feature_keys else set()
    if feats:
        backend = scene.run.backend
        lacking = feats - e.features.get(backend, feats) if backend != "auto" else set()
        if lacking:
            keys = ", ".join(e.feature_keys[f] for f in sorted(lacking))
            able = [b for b in available if feats <= e.features.get(b, set())]
            raise ValueError(f"run.backend: {backend!r} does not implement {keys}; "
                             f"use one of {', '.join(able)} or 'auto'")
        available = {b: m for b, m in available.items() if feats <= e.features.get(b, set())}
    return choose(scene.run.backend, scene.run.device, available, scene.model.kind)


def make_kernel(scene, plan=None):
    """A kernel specialised on the scene (kernels are cached on the plan by each backend)."""
    backend, device = resolve(scene)
    plan = plan or plan_from_scene(scene)
    cls = kernel_class(scene.model.kind, backend)
    return cls(plan) if backend == "numpy" else cls(plan, device=device)


@lru_cache(maxsize=None)
def _planner(kind: str) -> Callable:
    return load(entry(kind).planner)


@lru_cache(maxsize=None)
def _loaded(path: str) -> Any:
    return load(path)


@lru_cache(maxsize=64)
def kernel_class(kind: str, backend: str):
    """The kernel class of ``kind`` on ``backend`` (the backend is imported here, not before)."""
    return load(entry(kind).kernels[backend])


def derived_variables(kind: str, state: dict, plan) -> dict:
    """The model's derived result variables (``{}`` when it defines none)."""
    e = entry(kind)
    return _loaded(e.variables)(state, plan) if e.variables else {}


def comparisons(kind: str, res) -> list:
    """The model's comparisons with theory (``[]`` when it defines none)."""
    e = entry(kind)
    return _loaded(e.compare)(res) if e.compare else []


def theory_curves(kind: str, res, what: str) -> list:
    """The model's theory curves of observable ``what`` (``[]`` when it defines none)."""
    e = entry(kind)
    return _loaded(e.curves)(res, what) if e.curves else []
