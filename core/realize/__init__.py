"""Realization: exact build123d parts from an InterfaceModel (docs/design.md section 4.4, "Realization")."""

from core.realize.realization import Realization, RealizationError, realize

__all__ = ["Realization", "RealizationError", "realize"]
