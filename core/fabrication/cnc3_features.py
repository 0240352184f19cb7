"""The cnc3 rules that involve two faces of a part: sharp inside corners along a tool axis, slots
narrower than 2R + C and teeth thinner than 2R (lengths in mm; see docs/design.md, "cnc3: the
cuttability rules").  Setups are unit tool axes; indices are 0-based into the part's faces() and
the setup list.
"""
from __future__ import annotations

import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_Line

from core.fabrication import probes
from core.fabrication.part_geometry import COS_TOL, SIN_TOL, PartGeometry
from core.realize.topology import two_face_edges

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
    return probes.is_inside(geo.part.wrapped, q, 0.1 * geo.tol)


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


def sharp_corners(geo: PartGeometry, setups: list[np.ndarray]) -> list[dict]:
    """Concave straight edges (at least one face a cut face) that run along a setup's axis between
    two faces that are walls (or rounds) of that setup, unless another setup makes the edge as a
    floor against a wall."""
    out = []
    for k, edge, a, b in two_face_edges(geo.part):
        if not (geo.faces[a].is_cut or geo.faces[b].is_cut):
            continue
        curve = BRepAdaptor_Curve(edge)
        if curve.GetType() != GeomAbs_Line:
            continue
        t0, t1 = curve.FirstParameter(), curve.LastParameter()
        p0, p1 = np.array(curve.Value(t0).Coord()), np.array(curve.Value(t1).Coord())
        if np.linalg.norm(p1 - p0) <= geo.tol:
            continue
        tan = (p1 - p0) / np.linalg.norm(p1 - p0)
        along = [s for s, d in enumerate(setups) if abs(tan @ d) >= COS_TOL
                 and geo.face_class(a, d).kind in ("wall", "round") and geo.face_class(b, d).kind in ("wall", "round")]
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
        out.append({"edge": k, "faces": [a, b], "p0": p0.tolist(), "p1": p1.tolist(), "setup": along[0],
                    "turn_deg": ang})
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
    for p, inner in zip(g.samples.points, g.samples.interior):
        if not inner:
            continue
        hit = geo.caster.first_hit(p + sign * geo.ray_offset * n, sign * n)
        if hit is None:
            continue
        dist, face = hit
        if geo.face_index(face) == j and abs(dist + geo.ray_offset - sep) <= 10 * geo.ray_offset:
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
    planes = [i for i, g in enumerate(geo.faces) if g.surface == "plane" and g.normal is not None]
    slots, teeth = [], []
    for x, i in enumerate(planes):
        for j in planes[x + 1:]:
            gi, gj = geo.faces[i], geo.faces[j]
            if gi.normal @ gj.normal > -COS_TOL or not (gi.is_cut or gj.is_cut):
                continue
            sep = float((gj.origin - gi.origin) @ gi.normal)  # > 0: j is in front of i (facing)
            s = _wall_setup(geo, i, setups)
            if s is None or abs(sep) <= tol:
                continue
            if 0 < sep < 2 * R + clearance - tol:
                where = _first_hit_on(geo, i, j, 1.0, sep)
                if where is None:
                    where = _first_hit_on(geo, j, i, 1.0, sep)
                if where is not None:
                    slots.append({"faces": [i, j], "setup": s, "width": sep, "point": where.tolist()})
            elif sep < 0 and -sep < 2 * R - tol and gi.is_cut and gj.is_cut:
                where = _first_hit_on(geo, i, j, -1.0, -sep)
                if where is None:
                    where = _first_hit_on(geo, j, i, -1.0, -sep)
                if where is not None:
                    teeth.append({"faces": [i, j], "setup": s, "width": -sep, "point": where.tolist()})
    return slots, teeth
