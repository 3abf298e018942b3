"""Built-in scenes, shipped as TOML files in ``grainstress/scene/builtin``: the paper's cases, one per
report figure and per main case (``grainstress scenes`` lists them with their one-line descriptions;
the report runs these same files, at its CI size, with overrides for ``--full``)."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from grainstress.scene.errors import SceneError
from grainstress.scene.scene import Scene

DEFAULT = "default"


def _folder():
    return resources.files("grainstress.scene") / "builtin"


def builtin_scenes() -> dict[str, str]:
    """Map of built-in scene name -> its one-line description."""
    out = {}
    for entry in sorted(_folder().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            scene = Scene.from_toml_text(entry.read_text())
            out[entry.name[:-5]] = scene.description.splitlines()[0] if scene.description else ""
    return out


def builtin_scene_text(name: str = DEFAULT) -> str:
    """The TOML text of the built-in scene ``name``, as shipped (comments included): what
    ``grainstress show NAME`` prints, to copy and edit."""
    entry = _folder() / f"{name}.toml"
    if not entry.is_file():
        raise SceneError([f"(scene): no built-in scene {name!r}; built-in: {', '.join(builtin_scenes())}"])
    return entry.read_text()


def builtin_scene(name: str = DEFAULT) -> Scene:
    """The built-in scene ``name`` (``grainstress/scene/builtin/NAME.toml``), validated."""
    return Scene.from_toml_text(builtin_scene_text(name))


def load_scene(spec: str | Path | None) -> Scene:
    """A scene from a TOML path, or a built-in name, or the default when ``None``."""
    if spec is None:
        return builtin_scene(DEFAULT)
    path = Path(spec)
    if path.suffix == ".toml" or path.exists():
        return Scene.from_toml(path)
    return builtin_scene(str(spec))
