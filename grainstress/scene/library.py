"""Built-in example scenes, shipped as TOML files in ``grainstress/scene/builtin``."""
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


def builtin_scene(name: str = DEFAULT) -> Scene:
    entry = _folder() / f"{name}.toml"
    if not entry.is_file():
        raise SceneError([f"(scene): no built-in scene {name!r}; built-in: {', '.join(builtin_scenes())}"])
    return Scene.from_toml_text(entry.read_text())


def load_scene(spec: str | Path | None) -> Scene:
    """A scene from a TOML path, or a built-in name, or the default when ``None``."""
    if spec is None:
        return builtin_scene(DEFAULT)
    path = Path(spec)
    if path.suffix == ".toml" or path.exists():
        return Scene.from_toml(path)
    return builtin_scene(str(spec))
