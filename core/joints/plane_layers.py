"""Layered plane partitions: parts made of prisms, one plane region per part in each layer along an axis.

A layer is a partition of the plane (local x, y) into one simple polygon per part, extruded over the
layer's extent along the local z axis; a part is the union of its prisms, clipped to the shape by the
caller.  Every wall is then parallel to z and every face between layers is perpendicular to it, so a part
is cut from +z and -z (walls, floors) plus its end.  Lengths in mm.

* Tool rounds (radius R > 0): every concave corner of a region that lies inside the shape's section (the
  `inside` predicate) becomes a round of radius R, what a flat end mill along z leaves; the material comes
  from the region in the corner's outer wedge, whose convex corner gets the matching round (exact mates).
* Clearance C: every region is eroded by C/2 in the plane (straight walls move C/2, concave rounds grow to
  R + C/2, convex ones shrink to R - C/2), and where two layers meet a part keeps C/2 off the other parts
  of the next layer (its prisms stop C/2 short of the layer boundary, and only the common part of its
  two regions, both eroded, crosses it).  Two parts are then C apart on every wall and every layer face.
* Faces: a wall that runs on in the same plane (or round) across a layer boundary is one face, not three
  (the lower layer's, the crossing's C high strip, the upper layer's): merged across the boundary's edges
  only, so the layer faces and every other face keep their own edges.  A C high strip would be a sliver
  for the CAM, and a contact region C wide between two parts' strips where a mitre runs through two layers.
"""

from __future__ import annotations

from dataclasses import dataclass

import build123d as bd
import numpy as np
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TopTools import TopTools_MapOfShape

from core.errors import InputError

Point = tuple[float, float]
TURN = 1e-12  # |cross| below this: a straight vertex, not a corner


class LayerError(InputError):
    """A layered partition that cannot be built (a boolean that fell apart)."""


@dataclass
class Layer:
    """One layer: its extent along local z (mm) and, per part, a counterclockwise polygon in local (x, y)."""

    z: tuple[float, float]
    regions: list[list[Point]]


def _face(points: list[Point]) -> bd.Face:
    return bd.Face(bd.Wire.make_polygon([bd.Vector(x, y, 0.0) for x, y in points], close=True))


def _one_face(shape, what: str) -> bd.Face:
    faces = shape.faces() if shape is not None else []
    if len(faces) != 1:
        raise LayerError(f"the layered partition made {what} as {len(faces)} faces, not one")
    return faces[0]  # the boolean cleaned it


def concave_corners(poly: list[Point], inside) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(vertex, unit ray to the previous vertex, unit ray to the next) of each concave corner of a
    counterclockwise polygon that lies inside the shape (inside(x, y) is True)."""
    p = np.asarray(poly, dtype=float)
    out = []
    for k in range(len(p)):
        prev, v, nxt = p[k - 1], p[k], p[(k + 1) % len(p)]
        e_in, e_out = v - prev, nxt - v
        if e_in[0] * e_out[1] - e_in[1] * e_out[0] < -TURN and inside(*v):
            out.append((v, -e_in / np.linalg.norm(e_in), e_out / np.linalg.norm(e_out)))
    return out


def corner_round(v: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float) -> tuple[bd.Face, float]:
    """(round, reach): the round of radius `radius` (mm) in the wedge between the unit rays a and b from v
    (angle < 180 deg), the region between v and the arc tangent to both rays, built from its two straight
    edges and the arc; reach (mm): how far its tangent points lie from v (it lies within that of v).  Added
    to the region whose concave corner v is, it rounds it; removed from the region in the wedge, it rounds
    that one's convex corner alike."""
    half = 0.5 * float(np.arccos(np.clip(a @ b, -1.0, 1.0)))
    w = (a + b) / np.linalg.norm(a + b)
    centre = v + w * radius / np.sin(half)
    reach = radius / np.tan(half)
    p, q, mid = (bd.Vector(x, y, 0.0) for x, y in (v + reach * a, v + reach * b, centre - w * radius))
    corner = bd.Vector(v[0], v[1], 0.0)
    edges = [bd.Edge.make_line(corner, p), bd.Edge.make_three_point_arc(p, mid, q), bd.Edge.make_line(q, corner)]
    return bd.Face(bd.Wire(edges)), reach


def _near(poly: list[Point], v: np.ndarray, reach: float) -> bool:
    """Whether the polygon comes within reach (mm) of v: inside it, or an edge that close."""
    p = np.asarray(poly, dtype=float)
    q = np.roll(p, -1, axis=0)
    e = q - p
    t = np.clip(np.einsum("ij,ij->i", v - p, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    if np.min(np.linalg.norm(p + t[:, None] * e - v, axis=1)) <= reach * (1 + 1e-9):
        return True
    crossings = (p[:, 1] > v[1]) != (q[:, 1] > v[1])
    x_at = p[:, 0] + (v[1] - p[:, 1]) * e[:, 0] / np.where(e[:, 1] == 0, 1.0, e[:, 1])
    return bool(np.count_nonzero(crossings & (x_at > v[0])) % 2)


def rounded_regions(regions: list[list[Point]], radius: float, inside) -> list[bd.Face]:
    """The layer's regions as faces, each concave corner inside the shape a round of `radius` (mm; 0: sharp),
    taken from the regions in its outer wedge (those that come within the round's reach of the corner: one
    fuse and one cut per region, with all its rounds at once)."""
    faces = [_face(poly) for poly in regions]
    if radius <= 0:
        return faces
    added: list[list[bd.Face]] = [[] for _ in regions]
    taken: list[list[bd.Face]] = [[] for _ in regions]
    for k, poly in enumerate(regions):
        for v, a, b in concave_corners(poly, inside):
            piece, reach = corner_round(v, a, b, radius)
            added[k].append(piece)
            for j, other in enumerate(regions):
                if j != k and _near(other, v, reach):
                    taken[j].append(piece)
    for k in range(len(faces)):
        if added[k]:
            faces[k] = _one_face(faces[k].fuse(*added[k]), "a rounded region")
        if taken[k]:
            faces[k] = _one_face(faces[k].cut(*taken[k]), "a region beside a round")
    return faces


def _eroded(face: bd.Face, delta: float) -> bd.Face:
    """The face shrunk by delta mm (its rounds stay rounds: concave ones grow, convex ones shrink)."""
    if delta <= 0:
        return face
    return bd.Face(face.outer_wire().offset_2d(-delta, kind=bd.Kind.INTERSECTION))


def _prism(face: bd.Face, z0: float, z1: float) -> bd.Solid:
    return bd.Solid.extrude(face.moved(bd.Location((0.0, 0.0, z0))), bd.Vector(0.0, 0.0, z1 - z0))


def _merged_across(solid: bd.Solid, heights: list[float]) -> bd.Solid:
    """The solid with its coplanar (or coaxial) faces merged across the horizontal edges at these local
    heights (mm) and nowhere else: every other edge is kept, so no other faces merge."""
    tol = 1e-6  # mm: the heights lie C/2 or more apart, C = 0 gives each one twice
    keep = TopTools_MapOfShape()
    for e in solid.edges():
        box = e.bounding_box()
        flat = box.max.Z - box.min.Z <= tol
        if not (flat and min(abs(box.min.Z - h) for h in heights) <= tol):
            keep.Add(e.wrapped)
    unify = ShapeUpgrade_UnifySameDomain(solid.wrapped, False, True, False)
    unify.KeepShapes(keep)
    unify.Build()
    return bd.Solid(unify.Shape())  # its validity: the design's tiling check (every final and nominal part)


def layered_solids(layers: list[Layer], radius: float, clearance: float, inside, plane: bd.Plane) -> list[bd.Solid]:
    """Each part's prisms (module docstring) fused, in the model frame (`plane`: local x, y, z), unclipped.

    layers: lowest first, each one's top the next one's bottom; the lowest one's bottom and the highest
    one's top lie beyond the shape.  radius: the tool's (mm, 0: sharp corners); clearance: C (mm)."""
    g = clearance / 2
    per_layer = [[_eroded(f, g) for f in rounded_regions(lay.regions, radius, inside)] for lay in layers]
    loc = bd.Location(plane)
    boundaries = [h for lay in layers[:-1] for h in (lay.z[1] - g, lay.z[1] + g)]
    out = []
    for k in range(len(layers[0].regions)):
        pieces = []
        for i, lay in enumerate(layers):
            lo = lay.z[0] + (g if i > 0 else 0.0)
            hi = lay.z[1] - (g if i < len(layers) - 1 else 0.0)
            pieces.append(_prism(per_layer[i][k], lo, hi))
            if g > 0 and i < len(layers) - 1:  # across the boundary: only where both layers' regions are
                common = per_layer[i][k].intersect(per_layer[i + 1][k])
                for f in common.faces() if common is not None else []:
                    pieces.append(_prism(f, lay.z[1] - g, lay.z[1] + g))
        with bd.SkipClean():  # faces stay split by layer but for the walls that run on (module docstring)
            solids = pieces[0].fuse(*pieces[1:]).solids()
        if len(solids) != 1:
            raise LayerError(f"the layered partition made part {k + 1} as {len(solids)} solids, not one")
        out.append(_merged_across(solids[0], boundaries).moved(loc))
    return out
