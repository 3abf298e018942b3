"""The base class of every scene section (defined with the model sections, in
:mod:`grainstress.models.section`, so that the model folders never import the scene package)."""
from grainstress.models.section import Section

__all__ = ["Section"]
