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
