"""One face per flat or round of a board joint's part: the coplanar fragments its booleans leave merged,
but never a cut face with a face on the input's own surface (docs/design.md section 18).

The board joint builds each part with SkipClean (core.joints.board_joint), so a slot floor is as many faces
as the pieces that shaped it (a 0.2 mm strip where the clearance cut met it, the rest beside it) and a
dogbone round is split where it crosses the pieces' seams.  A full clean would also merge a finger's inner
face (cut: it meets the other board) with its board's inner face (the input's surface), which the cnc3
checker and the machining summary tell apart face by face.  So the seams between an input face and a cut
face are kept and every other seam of equal surfaces is removed (ShapeUpgrade_UnifySameDomain with those
edges kept).  The solid is the same point set; only its faces are fewer.
"""

from __future__ import annotations

import build123d as bd
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepTools import BRepTools
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.gp import gp_Pnt2d
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_ON, TopAbs_OUT
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Face
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

from core.geometry.topology import listed, raw_faces

ON_INPUT_REL = 1e-7  # a face point this close (share of the input's diagonal) to its boundary is on it
GRID = 7  # parameter grid per face side for a point inside the face


def _inside_point(face) -> bd.Vector | None:
    """A point of the face strictly inside its boundary (parameter grid, the face's own 2D classifier)."""
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    fclass = BRepTopAdaptor_FClass2d(face, 1e-9)
    surf = BRepAdaptor_Surface(face)
    for a in range(1, GRID):
        for b in range(1, GRID):
            uv = gp_Pnt2d(u0 + (u1 - u0) * (a / GRID + 0.013), v0 + (v1 - v0) * (b / GRID + 0.017))
            if fclass.Perform(uv) not in (TopAbs_OUT, TopAbs_ON):
                return surf.Value(uv.X(), uv.Y())
    return None


def on_input(faces: list[TopoDS_Face], shape: bd.Shape) -> list[bool]:
    """Per face of a part (raw faces, core.geometry.topology), whether it lies on the input's surface: a point
    inside it is ON the input solid's boundary.  A face with no inside point found counts as on the input
    (kept apart)."""
    tol = ON_INPUT_REL * shape.bounding_box().diagonal
    classifier = BRepClass3d_SolidClassifier(shape.wrapped)
    out = []
    for f in faces:
        p = _inside_point(f)
        if p is None:
            out.append(True)
            continue
        classifier.Perform(p, tol)
        out.append(classifier.State() == TopAbs_ON)
    return out


def merged_faces(part: bd.Solid, shape: bd.Shape) -> bd.Solid:
    """The part with its coplanar (and coaxial) fragments merged, the seams between input and cut faces
    kept (module docstring)."""
    faces = raw_faces(part)  # not faces(): its wrappers cost 0.15 s a cabinet build (design.md 17.14)
    flags = {hash(f): flag for f, flag in zip(faces, on_input(faces, shape))}
    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(part.wrapped, TopAbs_EDGE, TopAbs_FACE, ancestors)
    unify = ShapeUpgrade_UnifySameDomain(part.wrapped, True, True, True)
    for k in range(1, ancestors.Extent() + 1):
        faces = listed(ancestors.FindFromIndex(k))
        if len({flags[hash(TopoDS.Face_s(f))] for f in faces}) > 1:
            unify.KeepShape(ancestors.FindKey(k))
    unify.Build()
    solids = bd.Shape.cast(unify.Shape()).solids()
    if len(solids) != 1:
        raise RuntimeError(f"merging a board part's faces gave {len(solids)} solids, not one")
    return solids[0]
