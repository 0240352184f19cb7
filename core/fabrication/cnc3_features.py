"""The cnc3 rules that involve two faces of a part: sharp inside corners along a tool axis, slots
narrower than 2R + C and teeth thinner than 2R (lengths in mm; see docs/design.md, "cnc3: the
cuttability rules").  Setups are unit tool axes; indices are 0-based into the part's faces() and
the setup list.
"""

from __future__ import annotations

import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRep import BRep_Tool
from OCP.GeomAbs import GeomAbs_Line
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from core.fabrication import probes
from core.fabrication.part_geometry import COS_TOL, SIN_TOL, PartGeometry
from core.geometry.topology import listed

MIN_CORNER_DEG = 1.0  # a concave edge whose faces turn by less than this is tangent, not a corner
CORNER_PROBE_REL = 1e-4  # of the model's size: how far from an edge its concavity is probed


def _normal_on_edge(geo: PartGeometry, i: int, edge, t: float) -> np.ndarray | None:
    """Outward normal of face i at parameter t of an edge it bounds (through the edge's pcurve)."""
    face = geo.faces[i].face
    uv = BRepAdaptor_Curve2d(edge, face).Value(t)
    return probes.outward_normal(BRepAdaptor_Surface(face), face, uv.X(), uv.Y())


def _is_concave(geo: PartGeometry, p: np.ndarray, na: np.ndarray, nb: np.ndarray) -> bool:
    """A point a small step from the edge along na - nb is outside the part at a convex edge and
    inside it at a concave one (in the cross-section, the step leaves face a's side of face b's
    plane, i.e. the wedge of material for a convex edge, its complement for a concave one)."""
    w = na - nb
    q = p + CORNER_PROBE_REL * geo.length * w / np.linalg.norm(w)
    return geo.is_inside(q, 0.1 * geo.tol)


def _floor_against_wall(geo: PartGeometry, a: int, b: int, setups: list[np.ndarray]) -> bool:
    """Some setup makes the edge as a flat end mill's bottom corner: one face a reachable floor, the
    other a wall or round there."""
    for d in setups:
        ka, kb = geo.face_class(a, d).kind, geo.face_class(b, d).kind
        if ka == "floor" and kb in ("wall", "round") and geo.blocked_at(a, d) is None:
            return True
        if kb == "floor" and ka in ("wall", "round") and geo.blocked_at(b, d) is None:
            return True
    return False


def _cut_face_edges(geo: PartGeometry):
    """(edge, face a, face b) for every edge of a cut face shared by exactly two faces (mesh-made
    parts have thousands of edges between input faces: only the cut faces' edges are walked)."""
    fmap = TopTools_IndexedMapOfShape()
    for g in geo.faces:
        fmap.Add(g.face)
    anc = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(geo.part.wrapped, TopAbs_EDGE, TopAbs_FACE, anc)
    seen = TopTools_IndexedMapOfShape()
    for g in geo.faces:
        if not g.is_cut:
            continue
        exp = TopExp_Explorer(g.face, TopAbs_EDGE)
        while exp.More():
            e = exp.Current()
            exp.Next()
            if seen.Contains(e) or BRep_Tool.Degenerated_s(TopoDS.Edge_s(e)):
                continue
            seen.Add(e)
            faces = listed(anc.FindFromKey(e)) if anc.Contains(e) else []
            if len(faces) == 2:
                a, b = (fmap.FindIndex(f) - 1 for f in faces)
                if a >= 0 and b >= 0 and a != b:
                    yield TopoDS.Edge_s(e), a, b


def sharp_corners(geo: PartGeometry, setups: list[np.ndarray]) -> list[dict]:
    """Concave straight edges (at least one face a cut face) that run along a setup's axis between
    two faces that are walls (or rounds) of that setup, unless another setup makes the edge as a
    floor against a wall."""
    out = []
    for edge, a, b in _cut_face_edges(geo):
        curve = BRepAdaptor_Curve(edge)
        if curve.GetType() != GeomAbs_Line:
            continue
        t0, t1 = curve.FirstParameter(), curve.LastParameter()
        p0, p1 = np.array(curve.Value(t0).Coord()), np.array(curve.Value(t1).Coord())
        if np.linalg.norm(p1 - p0) <= geo.tol:
            continue
        tan = (p1 - p0) / np.linalg.norm(p1 - p0)
        along = [
            s
            for s, d in enumerate(setups)
            if abs(tan @ d) >= COS_TOL
            and geo.face_class(a, d).kind in ("wall", "round")
            and geo.face_class(b, d).kind in ("wall", "round")
        ]
        if not along:
            continue
        tm = 0.5 * (t0 + t1)
        na, nb = _normal_on_edge(geo, a, edge, tm), _normal_on_edge(geo, b, edge, tm)
        if na is None or nb is None or np.linalg.norm(np.cross(na, nb)) < np.sin(np.radians(MIN_CORNER_DEG)):
            continue
        pm = np.array(curve.Value(tm).Coord())
        if not _is_concave(geo, pm, na, nb) or _floor_against_wall(geo, a, b, setups):
            continue
        ang = float(np.degrees(np.arccos(np.clip(na @ nb, -1.0, 1.0))))
        out.append({"faces": [a, b], "p0": p0.tolist(), "p1": p1.tolist(), "setup": along[0], "turn_deg": ang})
    return out


def _wall_setup(geo: PartGeometry, i: int, setups: list[np.ndarray]) -> int | None:
    """First setup in which planar face i is a wall."""
    n = geo.faces[i].normal
    return next((s for s, d in enumerate(setups) if abs(n @ d) <= SIN_TOL), None)


def _first_hit_on(geo: PartGeometry, i: int, j: int, sign: float, sep: float) -> np.ndarray | None:
    """A sample of face i from which the ray along sign * n_i (outwards +1, into the material -1)
    first meets the part on face j, at the planes' separation: the space between is empty
    (outwards) or all material (inwards) there.  None if no sample sees face j that way."""
    g = geo.faces[i]
    n = g.normal
    pts = g.samples.points[g.samples.interior]
    for p, hit in zip(pts, geo.caster.hits(pts + sign * geo.ray_offset * n, sign * n)):
        if hit is not None and hit[1] == j and abs(hit[0] + geo.ray_offset - sep) <= 10 * geo.ray_offset:
            return p
    return None


def slots_and_teeth(geo: PartGeometry, setups: list[np.ndarray], clearance: float) -> tuple[list[dict], list[dict]]:
    """Parallel planar walls of one setup with opposite outward normals:
    * facing (each normal points at the other face) with empty space between, closer than 2R + C:
      a narrow slot (at least one of them a cut face);
    * back to back with material between, closer than 2R: a thin tooth (both cut faces).
    "Between" is tested along the normal: from some sample of one face, the ray along its normal
    (outwards for a slot, inwards for a tooth) first meets the part on the other face."""
    R, tol = geo.tool_radius, geo.tol
    planes = np.array([i for i, g in enumerate(geo.faces) if g.surface == "plane" and g.normal is not None], dtype=int)
    if len(planes) < 2:
        return [], []
    normal = np.array([geo.faces[i].normal for i in planes])
    origin = np.array([geo.faces[i].origin for i in planes])
    cut = np.array([geo.faces[i].is_cut for i in planes], dtype=bool)
    slots, teeth = [], []
    # each pair once: i a cut face, j any plane after it or any input plane (mesh inputs have thousands)
    for x in np.nonzero(cut)[0]:
        i = int(planes[x])
        sep = (origin - origin[x]) @ normal[x]  # > 0: j is in front of i (facing)
        near = (
            (normal @ normal[x] <= -COS_TOL)
            & (np.abs(sep) > tol)
            & (sep < 2 * R + clearance - tol)
            & (-sep < 2 * R - tol)
            & ((np.arange(len(planes)) > x) | ~cut)
        )
        s = _wall_setup(geo, i, setups) if near.any() else None
        if s is None:
            continue
        for y in np.nonzero(near)[0]:
            j, w = int(planes[y]), float(sep[y])
            if w > 0:
                where = _first_hit_on(geo, i, j, 1.0, w)
                if where is None:
                    where = _first_hit_on(geo, j, i, 1.0, w)
                if where is not None:
                    slots.append({"faces": sorted([i, j]), "setup": s, "width": w, "point": where.tolist()})
            elif cut[y]:
                where = _first_hit_on(geo, i, j, -1.0, -w)
                if where is None:
                    where = _first_hit_on(geo, j, i, -1.0, -w)
                if where is not None:
                    teeth.append({"faces": sorted([i, j]), "setup": s, "width": -w, "point": where.tolist()})
    return slots, teeth
