"""Scenes: validated, frozen TOML descriptions of a simulation (see :class:`Scene`)."""
from grainstress.scene.errors import SceneError
from grainstress.scene.library import builtin_scene, builtin_scene_text, builtin_scenes, load_scene
from grainstress.scene.scene import Scene, nominal_mean

__all__ = ["Scene", "SceneError", "builtin_scene", "builtin_scene_text", "builtin_scenes", "load_scene", "nominal_mean"]
