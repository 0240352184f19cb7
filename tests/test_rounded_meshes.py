"""The rounded parts' meshes (docs/design.md 17.18): the faces' interiors at ROUNDED_ANGLE keep the chordal
deflection (measured against the exact surfaces, not by BRepMesh's own control), the edges are cut as
before (plane faces identical), and without an interior angle the mesh is OCCT's own call's."""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.gp import gp_Pnt
from OCP.TopLoc import TopLoc_Location

from core.geometry.tessellation import ROUNDED_ANGLE, _mesh_parameters, triangulate
from core.geometry.topology import raw_faces

DEFLECTION = 0.15  # as the sphere design (1e-3 of its diagonal) on rounds of r = 1 mm


def _rounded() -> bd.Solid:
    """A quarter of a ball cut by two planes, its plane edges rounded (blend strips on the ball)."""
    ball = bd.Solid.make_sphere(40)
    cut = ball & bd.Box(40, 40, 40, align=(bd.Align.MIN, bd.Align.MIN, bd.Align.CENTER)).moved(bd.Location((3, 2, 0)))
    solid = cut.solids()[0]
    straight = [e for e in solid.edges() if e.geom_type == bd.GeomType.LINE or e.geom_type == bd.GeomType.CIRCLE]
    return bd.Solid(bd.fillet(straight, 1.0).wrapped)


def _fresh(shape: bd.Solid) -> bd.Solid:
    return bd.Solid(BRepBuilderAPI_Copy(shape.wrapped, True, False).Shape())


def _face_meshes(shape: bd.Solid) -> list[tuple[str, np.ndarray, np.ndarray]]:
    out = []
    for f in raw_faces(shape):
        tri = BRep_Tool.Triangulation_s(f, TopLoc_Location())
        nodes = np.array([tri.Node(k).Coord() for k in range(1, tri.NbNodes() + 1)])
        corners = np.array([tri.Triangle(k).Get() for k in range(1, tri.NbTriangles() + 1)]) - 1
        out.append((bd.Face(f).geom_type.name, nodes, corners))
    return out


def _worst_deviation(shape: bd.Solid) -> float:
    """Largest distance from a curved face's triangle centroids and edge midpoints to its exact surface."""
    worst = 0.0
    for f, (kind, nodes, corners) in zip(raw_faces(shape), _face_meshes(shape)):
        if kind == "PLANE":
            continue
        surf = BRep_Tool.Surface_s(f)
        t = nodes[corners]
        for q in np.concatenate([t.mean(axis=1), ((t + np.roll(t, 1, axis=1)) / 2).reshape(-1, 3)]):
            proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*q), surf)
            worst = max(worst, proj.LowerDistance())
    return worst


def test_without_an_interior_angle_the_mesh_is_occts_own_call():
    part = _rounded()
    old, new = _fresh(part), _fresh(part)
    BRepMesh_IncrementalMesh(old.wrapped, DEFLECTION, False, 0.2, False)
    BRepMesh_IncrementalMesh(new.wrapped, _mesh_parameters(DEFLECTION, 0.2, False, None))
    for (k1, n1, c1), (k2, n2, c2) in zip(_face_meshes(old), _face_meshes(new)):
        assert k1 == k2 and np.array_equal(n1, n2) and np.array_equal(c1, c2)


def test_rounded_interiors_keep_the_deflection_with_fewer_triangles_and_the_same_edges():
    part = _rounded()
    default, rounded = _fresh(part), _fresh(part)
    triangulate(default, DEFLECTION, parallel=False)
    triangulate(rounded, DEFLECTION, parallel=False, interior_angle=ROUNDED_ANGLE)

    def on_blends(shape: bd.Solid) -> int:
        return sum(len(c) for k, _, c in _face_meshes(shape) if k not in ("PLANE", "SPHERE"))

    assert on_blends(rounded) < 0.5 * on_blends(default)
    assert _worst_deviation(default) <= DEFLECTION and _worst_deviation(rounded) <= DEFLECTION
    # the edges are discretized as before: each plane face's mesh (made from its boundary) is the same
    for (k0, n0, c0), (k1, n1, c1) in zip(_face_meshes(default), _face_meshes(rounded)):
        if k0 == "PLANE":
            assert np.array_equal(n0, n1) and np.array_equal(c0, c1)
