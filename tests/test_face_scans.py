"""core.geometry.topology.listed: the shapes of an OCCT list, in order, as Python's own iteration gives them."""

from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_ListOfShape

from core.geometry.topology import listed


def test_listed_matches_iteration_for_every_length():
    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    anc = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(box, TopAbs_EDGE, TopAbs_FACE, anc)
    faces = [anc.FindFromIndex(1).First(), anc.FindFromIndex(1).Last(), anc.FindFromIndex(5).First()]
    for n in range(4):
        lst = TopTools_ListOfShape()
        for f in faces[:n]:
            lst.Append(f)
        got = listed(lst)
        assert len(got) == n
        assert all(a.IsSame(b) and a.Orientation() == b.Orientation() for a, b in zip(got, list(lst)))
    # an edge of a box has two faces, and they are distinct
    two = listed(anc.FindFromIndex(1))
    assert len(two) == 2 and not two[0].IsSame(two[1])


def test_cut_flags_of_located_and_curved_faces_by_their_centres():
    """plane_key_faces against each face's centre and normal (BRepGProp and build123d's normal_at):
    a box moved off the origin (located planes) and a cylinder (curved wall, two planar caps)."""
    import build123d as bd
    import numpy as np

    from core.realize.fabrication import plane_key_faces

    box = bd.Box(10, 20, 30).moved(bd.Location((5.0, -3.0, 2.0)))
    cyl = bd.Cylinder(4, 9).moved(bd.Location((0.0, 0.0, 2.0 + 4.5)))
    planes = [(np.array([1.0, 0, 0]), 10.0), (np.array([0, 0, -1.0]), -17.0), (np.array([0, 0, 1.0]), 2.0)]
    for part in (box, cyl):
        want = []
        for f in part.faces():
            c = np.array(tuple(f.center()))
            n = np.array(tuple(f.normal_at(f.center())))
            flat = f.geom_type == bd.GeomType.PLANE
            want.append(flat and any(abs(abs(m @ n) - 1) < 1e-9 and abs(m @ c - d) <= 1e-6 for m, d in planes))
        assert plane_key_faces(part, planes, 1e-6) == want
    assert sum(plane_key_faces(box, planes, 1e-6)) == 2  # x = 10 and z = 17 (the box spans z -13..17)
    assert sum(plane_key_faces(cyl, planes, 1e-6)) == 1  # the bottom cap at z = 2
