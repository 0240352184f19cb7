"""Which edges have room for a round of radius r (docs/design.md 17.11).

A round of radius r on an edge whose faces' normals are theta apart (the material angle is
pi - theta on a convex edge, pi + theta on a concave one) touches each face w = r tan(theta / 2)
from the edge.  When another edge of one of those faces, not meeting this edge at a vertex, lies
closer than w, the round's strip runs over it: OCCT then fails, or builds a face whose wires
cross (BRepCheck_IntersectingWires), and the whole part's attempt at r fails.  Such an edge gets r/2 in the
first attempt; the others keep r.  Lengths in mm.
"""

from __future__ import annotations

import math

import build123d as bd
from OCP.Bnd import Bnd_Box
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face

from core.geometry.topology import raw_faces, two_face_edges

_SAMPLES = (0.1, 0.5, 0.9)  # where along an edge its dihedral is read; the widest strip counts


def strip_width(edge: bd.Edge, face_a: bd.Face, face_b: bd.Face, radius: float) -> float:
    """The largest distance from the edge at which a round of `radius` touches its faces."""
    widest = 0.0
    for t in _SAMPLES:
        p = edge.position_at(t)
        cos = max(-1.0, min(1.0, face_a.normal_at(p).dot(face_b.normal_at(p))))
        theta = math.acos(cos)
        if theta >= math.pi - 1e-9:  # a knife edge: no round fits
            return math.inf
        widest = max(widest, radius * math.tan(theta / 2))
    return widest


def _face_edges(face: TopoDS_Face) -> list[TopoDS_Edge]:
    out = []
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    while exp.More():
        out.append(TopoDS.Edge_s(exp.Current()))
        exp.Next()
    return out


def _vertex_keys(edge: TopoDS_Edge) -> set[int]:
    return {hash(v.wrapped) for v in bd.Edge(edge).vertices()}


def _box(edge: TopoDS_Edge) -> Bnd_Box:
    box = Bnd_Box()
    BRepBndLib.Add_s(edge, box)
    return box


def _closer_than(edge: TopoDS_Edge, others: list[TopoDS_Edge], width: float) -> bool:
    """Does an edge of `others` not sharing a vertex with `edge` come closer to it than width?"""
    own, reach = _vertex_keys(edge), _box(edge)
    reach.Enlarge(width)
    for other in others:
        if other.IsSame(edge) or reach.IsOut(_box(other)) or own & _vertex_keys(other):
            continue
        dist = BRepExtrema_DistShapeShape(edge, other)
        if dist.IsDone() and dist.Value() < width:
            return True
    return False


def round_radii(part: bd.Shape, edge_ids: list[int], radius: float) -> list[float]:
    """Per edge of edge_ids (indices into part.edges()): radius where the round has room, radius / 2
    where its strip reaches another edge of one of its two faces."""
    faces, raw = part.faces(), raw_faces(part)
    edges = part.edges()
    face_edges: dict[int, list[TopoDS_Edge]] = {}
    sides = {k: (a, b) for k, _, a, b in two_face_edges(part)}
    out = []
    for k in edge_ids:
        if k not in sides:  # a seam or a non-manifold edge: no two faces to measure, OCCT decides
            out.append(radius)
            continue
        a, b = sides[k]
        width = strip_width(edges[k], faces[a], faces[b], radius)
        for f in (a, b):
            if f not in face_edges:
                face_edges[f] = _face_edges(raw[f])
        crowded = any(_closer_than(edges[k].wrapped, face_edges[f], width) for f in (a, b))
        out.append(radius / 2 if crowded else radius)
    return out
