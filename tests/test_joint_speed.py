"""The joint speed-ups give the answers of the slow paths they replace: the measured clearance gaps
(BRepExtrema on the faces, the touching test by face boxes) against BRepExtrema on the solids, and the
face triangles against build123d's Face.tessellate (small shapes, lengths in mm)."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest
from OCP.BRepExtrema import BRepExtrema_DistShapeShape

from core.geometry.tessellation import face_triangles
from core.joints import held_clearance as hc


def _solid_distance(a: bd.Solid, b: bd.Solid) -> float:
    """The slow formulation: BRepExtrema on the two solids (0 when one holds a vertex of the other)."""
    d = BRepExtrema_DistShapeShape(a.wrapped, b.wrapped)
    assert d.IsDone()
    return d.Value()


def _at(solid: bd.Solid, x: float, y: float, z: float) -> bd.Solid:
    return solid.moved(bd.Location((x, y, z)))


def _rounded_block() -> bd.Solid:
    """A 40 x 30 x 10 block with a rounded pocket: planes and concave cylinders, like a held post."""
    block = bd.Solid.make_box(40, 30, 10)
    pocket = _at(bd.Solid.make_box(20, 12, 8), 10, 9, 2)
    pocket = pocket.fillet(3.0, [e for e in pocket.edges() if abs(e.tangent_at(0.5).Z) > 0.99])
    return block.cut(pocket).solids()[0]


def _rounded_tenon() -> bd.Solid:
    """The pocket's tenon, 0.2 mm off its floor and walls (convex rounds of 2.8 about the pocket's 3)."""
    tenon = _at(bd.Solid.make_box(19.6, 11.6, 7.8), 10.2, 9.2, 2.2)
    return tenon.fillet(2.8, [e for e in tenon.edges() if abs(e.tangent_at(0.5).Z) > 0.99])


BOX = bd.Solid.make_box(10, 10, 10)
SMALL = bd.Solid.make_box(2, 2, 2)
CASES = {
    "apart": (BOX, _at(SMALL, 14, 4, 4), 4.0),
    "face contact": (BOX, _at(SMALL, 10, 4, 4), 0.0),
    "edge contact": (BOX, _at(SMALL, 10, 10, 4), 0.0),
    "inside": (BOX, _at(SMALL, 4, 4, 4), 0.0),
    "clearance gap": (BOX, _at(SMALL, 10.2, 4, 4), 0.2),
    "diagonal": (BOX, _at(SMALL, 13, 14, 4), 5.0),
    "tenon in a rounded pocket": (_rounded_block(), _rounded_tenon(), 0.2),
}


@pytest.mark.parametrize("name", list(CASES))
def test_min_distance_and_touch_agree_with_brepextrema_on_the_solids(name):
    a, b, expected = CASES[name]
    for s, t in ((a, b), (b, a)):
        slow = _solid_distance(s, t)
        assert slow == pytest.approx(expected, abs=1e-9)  # the hand-computed gap
        fast = hc._min_distance(s, t, "the pair")
        assert fast == slow or (slow == 0.0 and fast == 0.0)
        assert hc._touch(s, t) == (slow < hc.TOUCH)


def test_clearance_check_reports_the_pairs_and_the_smallest_gap():
    nominal = [BOX, _at(SMALL, 10, 4, 4), _at(SMALL, 20, 4, 4)]  # 1 and 2 touch; 3 is 8 mm off 2
    final = [BOX, _at(SMALL, 10.2, 4, 4), _at(SMALL, 20, 4, 4)]
    rec = hc.clearance_check(nominal, final, 0.2)
    assert [p["pair"] for p in rec["contact_pairs"]] == [[1, 2]]
    assert rec["min_distance_mm"] == pytest.approx(0.2, abs=1e-12)
    assert rec["ok"]
    tight = hc.clearance_check(nominal, [BOX, _at(SMALL, 10.1, 4, 4), final[2]], 0.2)
    assert not tight["ok"] and tight["min_distance_mm"] == pytest.approx(0.1, abs=1e-12)


def test_face_triangles_are_those_of_face_tessellate():
    def shape():  # built twice: each implementation meshes its own copy
        return _rounded_block().moved(bd.Location((1, 2, 3), (0, 0, 1), 30))

    faces_a, faces_b = shape().faces(), shape().faces()
    assert any(f.wrapped.Orientation() != faces_a[0].wrapped.Orientation() for f in faces_a)  # both orientations
    for fa, fb in zip(faces_a, faces_b):
        verts, tris = fa.tessellate(1e-3 * max(fa.bounding_box().diagonal, 1e-9))
        v, t = np.array([tuple(p) for p in verts]), np.array(tris)
        centres, areas = face_triangles(fb)
        assert np.array_equal(centres, v[t].mean(axis=1))
        assert np.array_equal(
            areas, 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1)
        )


def test_solid_classifier_answers_as_a_fresh_classifier_per_point():
    """probes.SolidClassifier (loaded once) against a fresh BRepClass3d_SolidClassifier per point, on points
    within a few tolerances of the rounded pocket's faces and edges (where the corner rule probes)."""
    from OCP.BRepClass3d import BRepClass3d_SolidClassifier
    from OCP.TopAbs import TopAbs_IN
    from OCP.gp import gp_Pnt

    from core.fabrication.probes import SolidClassifier

    block = _rounded_block()
    rng = np.random.default_rng(3)
    verts = np.array([tuple(v) for v in block.vertices()])
    pts = np.vstack([verts + rng.normal(0, 1e-3, verts.shape), rng.uniform((-1, -1, -1), (41, 31, 11), (60, 3))])
    tol = 1e-5
    reused = SolidClassifier(block.wrapped)
    got = [reused.inside(p, tol) for p in pts]
    fresh = [BRepClass3d_SolidClassifier(block.wrapped, gp_Pnt(*map(float, p)), tol).State() == TopAbs_IN for p in pts]
    assert got == fresh
    assert 0 < sum(got) < len(got)  # both answers occur


def _fingerprint(solid: bd.Solid) -> list:
    """A part's volume, then per face (in order) its surface type, area and centroid: equal lists mean
    the same faces in the same order, to the last bit."""
    rows: list = [solid.volume]
    for f in solid.faces():
        c = f.center(bd.CenterOf.MASS)
        rows.append((f.geom_type, f.area, c.X, c.Y, c.Z, len(f.edges())))
    return rows


@pytest.mark.parametrize(
    "name, radius",
    [("joint_post2", 3.0), ("joint_post4_two_heights", 0.0)],  # housed mortises (cnc3); two heights' slabs
)
def test_shared_held_node_builds_equal_fresh_builds(name, radius):
    """The nominal build that copies the clearance build's pieces (H, the rest, the slabs) makes the parts
    a build from scratch makes, and it leaves the clearance build's parts as they were."""
    from core.joints.gallery import GALLERY
    from core.joints.held_node import held_node_parts
    from core.joints.members import joint_from_members

    joint = joint_from_members(GALLERY[name]())
    feature = 0.02 * joint.shape.bounding_box().diagonal + 2 * radius + 0.4
    shared: dict = {}
    first = held_node_parts(joint, feature, tool_radius=radius, clearance=0.2, shared=shared)
    before = [_fingerprint(p) for p in first.parts]
    second = held_node_parts(joint, feature, tool_radius=radius, clearance=0.0, shared=shared)
    assert shared  # the second build took its clearance-independent pieces from the first
    fresh = held_node_parts(joint, feature, tool_radius=radius, clearance=0.0)
    assert [_fingerprint(p) for p in second.parts] == [_fingerprint(p) for p in fresh.parts]
    assert [_fingerprint(p) for p in first.parts] == before
    assert second.parts[second.held] is not first.parts[first.held]  # a copy: no shared meshes or curves
