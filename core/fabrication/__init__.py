"""Fabrication rules checked on final parts (lengths in mm).

`cnc3`: a 3-axis router with a flat end mill, each part fixed in a few setups (tool axes); `thickness`: no
material thinner than tau made by the cut, in every process.  These checks judge only the B-rep parts, the
input shape and the setups; they import nothing from the design stages."""

from core.fabrication.cnc3 import Cnc3Report, FaceCut, PartCuttability, check_assembly, check_part, propose_setups
from core.fabrication.faces import interface_metrics
from core.fabrication.thickness import ThinReport, thin_material

__all__ = [
    "Cnc3Report",
    "FaceCut",
    "PartCuttability",
    "check_assembly",
    "check_part",
    "propose_setups",
    "interface_metrics",
    "ThinReport",
    "thin_material",
]
