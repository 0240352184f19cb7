"""Raw OCCT faces of a shape, in the order of build123d's `shape.faces()`, without its wrappers.

build123d wraps and down-casts every face (about 40 us each): 0.3 s per pass over a 1.5k-face
mesh-made part.  Checks that only need the OCCT face use these; indices agree with faces().
"""
from __future__ import annotations

import build123d as bd
from OCP.TopAbs import TopAbs_FACE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Face


def raw_faces(shape: bd.Shape) -> list[TopoDS_Face]:
    """The shape's faces as TopoDS_Face, in faces() order (explorer order, repeats merged by hash
    keeping the last one, as build123d does)."""
    out: dict[int, TopoDS_Face] = {}
    exp = TopExp_Explorer(shape.wrapped, TopAbs_FACE)
    while exp.More():
        face = exp.Current()
        out[hash(face)] = face
        exp.Next()
    return [TopoDS.Face_s(f) for f in out.values()]
