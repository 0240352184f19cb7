"""Fabrication rules checked on final parts (lengths in mm)."""
from core.fabrication.thickness import ThinReport, thin_material

__all__ = ["ThinReport", "thin_material"]
