"""Solids as one binary B-rep and back, for handing shapes between processes.

OCCT's binary format keeps doubles as written, except unit vectors, which the reader normalises again
(a direction's components can come back one unit in the last place off).  Triangulations are not written.
"""

from __future__ import annotations

import io

import build123d as bd
from OCP.BinTools import BinTools, BinTools_FormatVersion
from OCP.BRep import BRep_Builder
from OCP.TopAbs import TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Shape


def to_bytes(solids: list[bd.Solid]) -> bytes:
    """The solids, in order, as one compound's binary B-rep (sub-shapes they share stay shared)."""
    builder, comp = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(comp)
    for s in solids:
        builder.Add(comp, s.wrapped)
    out = io.BytesIO()
    BinTools.Write_s(comp, out, False, False, BinTools_FormatVersion.BinTools_FormatVersion_CURRENT)
    return out.getvalue()


def from_bytes(blob: bytes) -> list[bd.Solid]:
    """to_bytes's solids, in their order."""
    shape = TopoDS_Shape()
    BinTools.Read_s(shape, io.BytesIO(blob))
    found = TopExp_Explorer(shape, TopAbs_SOLID)
    out = []
    while found.More():
        out.append(bd.Solid(TopoDS.Solid_s(found.Current())))
        found.Next()
    return out
