"""Scenes: validated, frozen TOML descriptions of a simulation (see :class:`Scene`)."""
from .errors import SceneError
from .library import builtin_scene, builtin_scenes, load_scene
from .scene import Scene, nominal_mean

__all__ = ["Scene", "SceneError", "builtin_scene", "builtin_scenes", "load_scene", "nominal_mean"]
