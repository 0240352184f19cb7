"""Convex polyhedra as exact build123d solids (planar faces, shared vertices).

Two entry points: `convex_from_points` (the hull of a point set, e.g. a tooth prism's 8 corners) and
`convex_from_halfspaces` (a bounded intersection of half-spaces a.x <= b, e.g. a cone cut by a box).
Coplanar hull facets are merged so each plane is one polygonal face.  Lengths in model units (mm).
"""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.BRep import BRep_Builder
from OCP.BRepBuilderAPI import (
    BRepBuilderAPI_MakeEdge,
    BRepBuilderAPI_MakeFace,
    BRepBuilderAPI_MakeVertex,
    BRepBuilderAPI_MakeWire,
)
from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection


class PolyhedronError(RuntimeError):
    """The half-spaces or points do not bound a solid (empty, flat or unbounded)."""


def _polygon_faces(points: np.ndarray, normals: np.ndarray, offsets: np.ndarray, scale: float) -> list:
    """One TopoDS face per plane n.x = d over the points on it, counter-clockwise seen from +n.

    Vertices and edges are shared between faces, so the faces form a closed shell without sewing.
    """
    tol = 1e-9 * scale
    verts = [BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, p))).Vertex() for p in points]
    edges: dict[tuple[int, int], object] = {}
    faces = []
    for n, d in zip(normals, offsets):
        idx = np.nonzero(np.abs(points @ n - d) <= tol)[0]
        if len(idx) < 3:
            continue
        on = points[idx]
        c = on.mean(axis=0)
        a = on[0] - c
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        ring = idx[np.argsort(np.arctan2((on - c) @ b, (on - c) @ a))]
        wire = BRepBuilderAPI_MakeWire()
        for p, q in zip(ring, np.roll(ring, -1)):
            key = (min(p, q), max(p, q))
            if key not in edges:
                edges[key] = BRepBuilderAPI_MakeEdge(verts[key[0]], verts[key[1]]).Edge()
            wire.Add(edges[key])
        plane = gp_Pln(gp_Pnt(*map(float, c)), gp_Dir(*map(float, n)))
        faces.append(BRepBuilderAPI_MakeFace(plane, wire.Wire(), True).Face())
    return faces


def _unique_rows(pts: np.ndarray, tol: float) -> np.ndarray:
    keep: list[np.ndarray] = []
    for p in pts:
        if not any(np.linalg.norm(p - q) <= tol for q in keep):
            keep.append(p)
    return np.array(keep)


def convex_from_points(points) -> bd.Solid:
    """The convex hull of `points` (n x 3, mm) as one closed solid with planar polygon faces."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    scale = float(np.ptp(pts, axis=0).max())
    if not np.isfinite(scale) or scale <= 0:
        raise PolyhedronError("points are all equal or not finite")
    pts = _unique_rows(pts, 1e-10 * scale)
    try:
        hull = ConvexHull(pts)
    except Exception as exc:  # qhull: flat or degenerate input
        raise PolyhedronError(f"points span no volume ({exc.__class__.__name__})") from exc
    # merge coplanar facets: qhull gives each triangle its (normal, offset); identical planes repeat
    planes: list[tuple[np.ndarray, float]] = []
    for eq in hull.equations:
        n, d = eq[:3], -eq[3]
        if not any(np.linalg.norm(n - m) < 1e-9 and abs(d - e) < 1e-9 * scale for m, e in planes):
            planes.append((n, d))
    verts = pts[hull.vertices]
    faces = _polygon_faces(verts, np.array([p[0] for p in planes]), np.array([p[1] for p in planes]), scale * 1e3)
    return _solid_from_faces(faces, hull.volume)


_VERTICES_KEPT = 256  # the cones of a realization and of its thin-rule rebuild (same centre) are asked again
_vertices: dict[tuple[bytes, bytes], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def halfspace_vertices(normals, offsets) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (deduplicated) of the bounded polyhedron {x : normals[k].x <= offsets[k]}, with the
    unit normals and offsets.  A pure function of its inputs' doubles: kept for the last
    _VERTICES_KEPT inputs (an LP and a qhull run each), handed out as copies."""
    a = np.asarray(normals, dtype=float).reshape(-1, 3)
    b = np.asarray(offsets, dtype=float).reshape(-1)
    key = (a.tobytes(), b.tobytes())
    if key not in _vertices:
        if len(_vertices) >= _VERTICES_KEPT:
            del _vertices[next(iter(_vertices))]
        _vertices[key] = _halfspace_vertices(a, b)
    pts, unit_a, unit_b = _vertices[key]
    return pts.copy(), unit_a.copy(), unit_b.copy()


def _halfspace_vertices(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    norms = np.linalg.norm(a, axis=1)
    a, b = a / norms[:, None], b / norms
    # Chebyshev centre: the interior point HalfspaceIntersection needs
    res = linprog(
        [0, 0, 0, -1],
        A_ub=np.hstack([a, np.ones((len(a), 1))]),
        b_ub=b,
        bounds=[(None, None)] * 3 + [(0, None)],
        method="highs-ds",
    )
    if res.status != 0 or res.x[3] <= 0:
        raise PolyhedronError("half-spaces have no common interior (or are unbounded)")
    hs = HalfspaceIntersection(np.hstack([a, -b[:, None]]), res.x[:3])
    pts = hs.intersections
    return _unique_rows(pts, 1e-9 * float(np.ptp(pts, axis=0).max())), a, b


def convex_from_halfspaces(normals, offsets) -> bd.Solid:
    """The polyhedron {x : normals[k].x <= offsets[k]} (must be bounded with an interior) as a solid."""
    pts, a, b = halfspace_vertices(normals, offsets)
    scale = float(np.ptp(pts, axis=0).max())
    vol = ConvexHull(pts).volume
    faces = _polygon_faces(pts, a, b, scale * 1e2)
    return _solid_from_faces(faces, vol)


def _solid_from_faces(faces: list, expected_volume: float) -> bd.Solid:
    builder = BRep_Builder()
    shell = TopoDS_Shell()
    builder.MakeShell(shell)
    for f in faces:
        builder.Add(shell, f)
    shell.Closed(True)
    solid_ = TopoDS_Solid()
    builder.MakeSolid(solid_)
    builder.Add(solid_, shell)
    solid = bd.Solid(solid_)
    if solid.volume < 0:
        solid = bd.Solid(solid.wrapped.Reversed())
    vol = solid.volume
    # a wrongly stitched shell shows in the volume; BRepCheck runs later on the finished parts
    if abs(vol - expected_volume) > 1e-6 * max(expected_volume, 1e-30):
        raise PolyhedronError(f"polyhedron came out invalid (volume {vol:.6g}, expected {expected_volume:.6g})")
    return solid
