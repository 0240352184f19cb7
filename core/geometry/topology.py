"""Raw OCCT faces and edges of a shape, in the order of build123d's `faces()` / `edges()`, without
its wrappers.

build123d wraps and down-casts every sub-shape (about 40 us each): 0.3 s per pass over a
1.5k-face mesh-made part.  Checks that only need the OCCT shapes use these; indices agree with
faces() and edges().
"""

from __future__ import annotations

import build123d as bd
from collections.abc import Iterator

from OCP.BRep import BRep_Tool
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape


def _raw(shape: bd.Shape, kind) -> list:
    """Sub-shapes of one kind in explorer order, repeats merged by hash keeping the last one (as
    build123d does)."""
    out: dict[int, object] = {}
    exp = TopExp_Explorer(shape.wrapped, kind)
    while exp.More():
        sub = exp.Current()
        out[hash(sub)] = sub
        exp.Next()
    return list(out.values())


def listed(shapes) -> list:
    """The shapes of a TopTools_ListOfShape, in its order.  Python iteration over an OCP list ends in a
    C++ stop_iteration exception, about 1 ms each (0.3 s per dihedral pass over a mesh-made part);
    First() and Last() cover the usual case of an edge's two faces."""
    n = shapes.Size()
    if n == 0:
        return []
    if n == 1:
        return [shapes.First()]
    if n == 2:
        return [shapes.First(), shapes.Last()]
    return list(shapes)


def raw_faces(shape: bd.Shape) -> list[TopoDS_Face]:
    """The shape's faces as TopoDS_Face, in faces() order."""
    return [TopoDS.Face_s(f) for f in _raw(shape, TopAbs_FACE)]


def two_face_edges(shape: bd.Shape) -> Iterator[tuple[int, TopoDS_Edge, int, int]]:
    """Every edge shared by exactly two faces: (its index in edges(), the edge, and the indices in
    faces() of its two faces).  Seam and boundary edges (one face, or more than two) are skipped."""
    face_index = TopTools_IndexedMapOfShape()
    for f in _raw(shape, TopAbs_FACE):
        face_index.Add(f)
    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape.wrapped, TopAbs_EDGE, TopAbs_FACE, ancestors)
    # build123d's edges() leaves out degenerated edges (a sphere's poles): so must the indices here
    edges = [e for e in _raw(shape, TopAbs_EDGE) if not BRep_Tool.Degenerated_s(TopoDS.Edge_s(e))]
    for k, e in enumerate(edges):
        if not ancestors.Contains(e):
            continue
        faces = listed(ancestors.FindFromKey(e))
        if len(faces) != 2:
            continue
        a, b = (face_index.FindIndex(f) - 1 for f in faces)
        if a >= 0 and b >= 0:
            yield k, TopoDS.Edge_s(e), a, b


def planes_only(shape: bd.Shape) -> bool:
    """Is every face of the shape a plane (as every mesh-made part's)?  Stops at the first other face."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.Geom import Geom_Plane
    from OCP.GeomAbs import GeomAbs_Plane

    exp = TopExp_Explorer(shape.wrapped, TopAbs_FACE)
    while exp.More():
        face = TopoDS.Face_s(exp.Current())
        # the surface's own type first: the adaptor (which also sees trimmed planes) costs 60 us a face
        if not isinstance(BRep_Tool.Surface_s(face), Geom_Plane):
            if BRepAdaptor_Surface(face).GetType() != GeomAbs_Plane:
                return False
        exp.Next()
    return True
