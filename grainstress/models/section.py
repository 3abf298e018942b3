"""Base class of every scene section (the shared ones in :mod:`grainstress.scene.sections`, each model's own in
``models/<model>/scene.py``): frozen, hashable, no unknown keys.

A scene is the cache key of the kernels specialised to it (see
the backends), so every section must be immutable and hashable:
lists in TOML become tuples here.
"""
from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Section(BaseModel):
    """A frozen, validated scene section that rejects unknown keys."""

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)
