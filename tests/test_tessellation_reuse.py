"""triangulate() skips BRepMesh when every face is a meshed plane: the triangles are those BRepMesh gives."""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepMesh import BRepMesh_IncrementalMesh

from core.geometry.tessellation import triangulate
from core.geometry.topology import planes_only


def _copy(shape: bd.Shape) -> bd.Shape:
    """An independent copy (own geometry, no mesh)."""
    return bd.Shape.cast(BRepBuilderAPI_Copy(shape.wrapped, True, False).Shape())


def _shapes() -> list[bd.Shape]:
    holed = bd.Solid.make_box(20, 20, 5) - bd.Solid.make_box(4, 4, 5).moved(bd.Location((8, 8, 0)))
    star = bd.extrude(bd.Polygon((0, 0), (10, 0), (5, 2), (10, 8), (0, 8), (3, 4), align=None), 4).solid()
    return [holed, star, bd.Solid.make_cylinder(5, 8)]


def test_planes_only():
    holed, star, cylinder = _shapes()
    assert planes_only(holed) and planes_only(star)
    assert not planes_only(cylinder) and not planes_only(bd.Solid.make_sphere(3))


def test_triangles_equal_brepmesh_on_every_call():
    """Coarser, finer and repeated deflections: the same triangles as calling BRepMesh first every time."""
    for shape in _shapes():
        a, b = _copy(shape), _copy(shape)
        for deflection in (0.1, 0.5, 0.05, 0.05, 1.0, 0.01):
            for angle in (0.2, 0.5):
                got = triangulate(a, deflection, angle)
                BRepMesh_IncrementalMesh(b.wrapped, deflection, False, angle, True)
                want = triangulate(b, deflection, angle)
                for x, y in zip(got, want):
                    assert x.shape == y.shape and np.array_equal(x, y)


def _reference_nodes(shape: bd.Shape) -> np.ndarray:
    """Every face's triangulation nodes, in face order, read one coordinate at a time (X(), Y(), Z())
    after OCCT's own transformation: a reading apart from triangulate()'s."""
    from OCP.BRep import BRep_Tool
    from OCP.TopLoc import TopLoc_Location

    out = []
    for face in shape.faces():
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face.wrapped, loc)
        for k in range(1, tri.NbNodes() + 1):
            p = tri.Node(k).Transformed(loc.Transformation())
            out.append((p.X(), p.Y(), p.Z()))
    return np.array(out, dtype=float)


def test_nodes_are_the_triangulation_nodes_also_on_moved_shapes():
    """The vertices triangulate() returns are OCCT's nodes bit for bit, with and without a location."""
    for shape in _shapes() + [bd.Solid.make_sphere(3)]:
        for placed in (shape, shape.moved(bd.Location((3, -4, 5), (1, 1, 0), 33))):
            got, _, _ = triangulate(placed, 0.05)
            want = _reference_nodes(placed)
            assert got.shape == want.shape and np.array_equal(got, want)
