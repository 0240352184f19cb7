"""Fabrication checks of the paper's Section 5.3 on realized parts (all lengths in mm, angles in degrees).

* islands:    a part that came out as several solids; all but its largest are merged into the
              part they touch most (by contact area: core.realize.island_contacts);
* dihedral:   the interior angle between two adjacent cut (contact) faces of one part, >= 18 deg;
(the thin-material rule, on the final parts, is core.fabrication.thickness.)
Mutual intersections are the tiling check's pairwise overlaps; self-intersections are BRepCheck's.
"""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.Geom import Geom_Plane
from OCP.GeomAbs import GeomAbs_Plane
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from core.geometry.tessellation import face_triangles
from core.geometry.topology import listed, raw_faces


def face_sample(face: bd.Face) -> tuple[np.ndarray, float] | None:
    """A point inside the face (centroid of its largest mesh triangle) and the face area."""
    centres, areas = face_triangles(face)
    if not len(areas):
        return None
    return centres[int(np.argmax(areas))], float(face.area)


def plane_key_faces(part: bd.Shape, planes: list[tuple[np.ndarray, float]], tol: float) -> list[bool]:
    """For each face of `part`: True when it is planar and lies on one of `planes` (n, d: n.x = d).

    The cut faces of a realized part are exactly those on a primitive's plane; testing planes is
    much cheaper than sampling distances to the shape's surface.
    """
    faces = raw_faces(part)
    if not planes:
        return [False] * len(faces)
    m = np.array([q[0] for q in planes])
    e = np.array([q[1] for q in planes])
    planar = [_plane_of(f) for f in faces]
    rows = [k for k, pl in enumerate(planar) if pl is not None]
    out = [False] * len(faces)
    if rows:
        n = np.array([planar[k][0] for k in rows])
        p = np.array([planar[k][1] for k in rows])
        on = ((np.abs(np.abs(n @ m.T) - 1) < 1e-9) & (np.abs(p @ m.T - e) <= tol)).any(axis=1)
        for k, hit in zip(rows, on):
            out[k] = bool(hit)
    return out


def _plane_of(face) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
    """A planar face's plane as (axis direction, location), None for other faces.  The surface's own
    type first: the adaptor (which also sees trimmed planes) costs 150 us a face, thousands per pass
    over a mesh-made part."""
    surf = BRep_Tool.Surface_s(face)
    if isinstance(surf, Geom_Plane):
        pl = surf.Pln()
    else:
        ad = BRepAdaptor_Surface(face)
        if ad.GetType() != GeomAbs_Plane:
            return None
        pl = ad.Plane()
    d, o = pl.Axis().Direction(), pl.Location()
    return (d.X(), d.Y(), d.Z()), (o.X(), o.Y(), o.Z())


def _plane_normal(face) -> np.ndarray | None:
    ad = BRepAdaptor_Surface(face)
    if ad.GetType() != GeomAbs_Plane:
        return None
    d = ad.Plane().Axis().Direction()
    n = np.array([d.X(), d.Y(), d.Z()])
    return -n if face.Orientation() == TopAbs_REVERSED else n


def interior_angle(faces: list, ks: list[int], edge, t: np.ndarray) -> float | None:
    """Interior angle (deg, 0..360) of the part at an edge between the planar faces faces[ks[0]] and
    faces[ks[1]]; t is the edge's unit tangent where it is measured.  None if a face is not planar.

    Inside each face, w = n x t (outward normal n, edge tangent t as the face orients it) points
    into the face; the edge is convex when w1 . n2 < 0, and the angle is acos(w1.w2) (convex) or
    360 - that (reflex).
    """
    ws, ns = [], []
    for k in ks:
        face = TopoDS.Face_s(faces[k])
        n = _plane_normal(face)
        oe = _edge_in_face(face, edge)
        if n is None or oe is None:
            return None
        ws.append(np.cross(n, -t if oe.Orientation() == TopAbs_REVERSED else t))
        ns.append(n)
    ang = math.degrees(math.acos(float(np.clip(ws[0] @ ws[1], -1, 1))))
    return 360.0 - ang if ws[0] @ ns[1] > 0 else ang


def _edge_in_face(face, edge):
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    while exp.More():
        if exp.Current().IsSame(edge):
            return exp.Current()
        exp.Next()
    return None


def small_dihedrals(part: bd.Shape, is_cut: list[bool], min_deg: float) -> list[dict]:
    """Edges where two planar cut faces of `part` meet at an interior angle (see interior_angle)
    below min_deg."""
    faces = raw_faces(part)
    fmap = TopTools_IndexedMapOfShape()
    for f in faces:
        fmap.Add(f)
    # outward plane normals once per face; an interior angle below min_deg needs n1.n2 < -cos(min_deg)
    normals = [(_plane_normal(TopoDS.Face_s(f)) if is_cut[k] else None) for k, f in enumerate(faces)]
    limit = -math.cos(math.radians(min(min_deg, 180.0))) if min_deg < 180.0 else 2.0
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(part.wrapped, TopAbs_EDGE, TopAbs_FACE, emap)
    # only edges of cut faces can qualify: walk those (mesh-made parts have thousands of other edges)
    cut_edges = TopTools_IndexedMapOfShape()
    for k, f in enumerate(faces):
        if is_cut[k]:
            TopExp.MapShapes_s(f, TopAbs_EDGE, cut_edges)
    out = []
    for c_i in range(1, cut_edges.Extent() + 1):
        e_i = emap.FindIndex(cut_edges.FindKey(c_i))
        if e_i <= 0:
            continue
        edge = TopoDS.Edge_s(emap.FindKey(e_i))
        anc = listed(emap.FindFromIndex(e_i))
        if len(anc) != 2:
            continue
        ks = [fmap.FindIndex(fa) - 1 for fa in anc]
        if min(ks) < 0 or not (is_cut[ks[0]] and is_cut[ks[1]]):
            continue
        n0, n1 = normals[ks[0]], normals[ks[1]]
        if n0 is None or n1 is None or (min_deg < 180.0 and float(n0 @ n1) > limit):
            continue
        curve = BRepAdaptor_Curve(edge)
        mid = 0.5 * (curve.FirstParameter() + curve.LastParameter())
        p, tv = curve.Value(mid), curve.DN(mid, 1)
        t = np.array([tv.X(), tv.Y(), tv.Z()])
        ang = interior_angle(faces, ks, edge, t / np.linalg.norm(t))
        if ang is not None and ang < min_deg:
            out.append({"point": [p.X(), p.Y(), p.Z()], "angle_deg": ang})
    return out
