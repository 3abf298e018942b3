"""The generated scene-schema page lists every key of every section with the bounds validation enforces."""
import re

import pytest
from pydantic import BaseModel

from grainstress.models import registry
from grainstress.scene import Scene, SceneError
from grainstress.scene.schema import schema_markdown

TEXT = schema_markdown()


def _section_classes():
    """Every pydantic model reachable from Scene (the sections and their nested tables)."""
    seen, todo = set(), [Scene]
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.add(cls)
        for f in cls.model_fields.values():
            for t in re.findall(r"[A-Za-z_][A-Za-z0-9_.]*", repr(f.annotation)):
                obj = _resolve(cls, t)
                if isinstance(obj, type) and issubclass(obj, BaseModel):
                    todo.append(obj)
    return seen


def _resolve(cls, dotted):
    import sys
    mod = sys.modules[cls.__module__]
    return getattr(mod, dotted.rsplit(".", 1)[-1], None)


def test_every_field_of_every_section_has_a_row():
    classes = _section_classes() | set(registry.SECTIONS)
    assert len(classes) > 20
    for cls in classes:
        for name in cls.model_fields:
            assert f"| `{name}` |" in TEXT, f"{cls.__name__}.{name}"


def test_every_model_kind_has_its_own_table():
    for kind in registry.MODELS:
        assert f'## `[model]` with `kind = "{kind}"`' in TEXT, kind


@pytest.mark.parametrize("key, row_bits, bad", [
    ("silo.width", ["| `width` | integer | required | ≥ 2"], 1),
    ("ensemble.realisations", ["| `realisations` | integer | required | ≥ 1"], 0),
])
def test_a_bound_in_the_table_is_the_one_validation_enforces(key, row_bits, bad):
    for bit in row_bits:
        assert bit in TEXT
    base = {"silo": {"width": 8, "height": 4}, "ensemble": {"realisations": 2}}
    with pytest.raises(SceneError, match=re.escape(key)):
        Scene.from_dict(base).replace(**{key: bad})
