"""Realization: exact build123d parts from an InterfaceModel (docs/design.md section 4.4, "Realization")."""

from core.realize.realization import Realization, RealizationError, name_parts, realize

__all__ = ["Realization", "RealizationError", "name_parts", "realize"]
