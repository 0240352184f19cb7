"""The thin rule's attribution of its samples to the input's own surface comes from the cnc3 checker's rule,
point by point (core.fabrication.input_faces.points_on_input; docs/design.md 6 and 7).

Checked against hand-computed answers (a plate whose top face is half stock, half cut; a cylinder whose side face
is half on the input), against a brute-force formulation that shares nothing with it (OCCT's solid classifier on
the input: a point of the part's surface is on the input's surface exactly when it classifies ON), and on a real
held joint's post sampled from meshes of two deflections and meshed again before the rule.
"""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy, BRepBuilderAPI_MakeVertex
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.TopAbs import TopAbs_ON
from OCP.gp import gp_Pnt

from core.fabrication.input_faces import points_on_input
from core.fabrication.part_geometry import LENGTH_TOL_REL
from core.fabrication.probes import bbox_diagonal
from core.fabrication.thickness import input_surface, surface_samples, thin_material, thin_rule
from core.geometry.tessellation import merged_tessellation
from core.geometry.topology import raw_faces


def _classified_on(inp: bd.Solid, points: np.ndarray) -> np.ndarray:
    """Brute force: each point ON the input solid's boundary (within the checker's tol)."""
    tol = LENGTH_TOL_REL * bbox_diagonal(inp.wrapped)
    cls = BRepClass3d_SolidClassifier(inp.wrapped)
    out = []
    for p in points:
        cls.Perform(gp_Pnt(*map(float, p)), tol)
        out.append(cls.State() == TopAbs_ON)
    return np.array(out, dtype=bool)


def _plate_under_block() -> tuple[bd.Solid, bd.Solid, bd.Solid]:
    """(plate, block, input): a 40 x 20 x 2 plate with a 20 x 20 x 18 block on its x > 20 half.  The plate's
    top face z = 2 is the input's surface for x < 20 and the cut between plate and block for x > 20."""
    plate = bd.Solid.make_box(40, 20, 2)
    block = bd.Solid.make_box(20, 20, 18).moved(bd.Location((20, 0, 2)))
    return plate, block, plate.fuse(block).clean().solids()[0]


def test_half_stock_top_face_splits_at_the_block():
    plate, _, inp = _plate_under_block()
    top = next(k for k, f in enumerate(plate.faces()) if abs(f.center().Z - 2) < 1e-9)
    rng = np.random.default_rng(4)
    pts = np.column_stack([rng.uniform(0, 40, 300), rng.uniform(0, 20, 300), np.full(300, 2.0)])
    pts = pts[np.abs(pts[:, 0] - 20) > 1e-3]  # off the seam, where both answers are right within tol
    got = points_on_input(input_surface(inp), raw_faces(plate), np.full(len(pts), top), pts)
    assert np.array_equal(got, pts[:, 0] < 20)  # by hand
    assert np.array_equal(got, _classified_on(inp, pts))
    assert 0 < got.sum() < len(got)


def test_half_stock_cylinder_side_splits_at_the_step():
    """A 10 mm cylinder 20 high inside an input that is that cylinder below z = 10 and a 15 mm one above: its
    one side face is the input's surface below z = 10, inside the input above.  The points lie on a chord
    0.01 mm inside the surface, as a triangulation's do."""
    part = bd.Solid.make_cylinder(10, 20)
    inp = part.fuse(bd.Solid.make_cylinder(15, 10).moved(bd.Location((0, 0, 10)))).clean().solids()[0]
    side = next(k for k, f in enumerate(part.faces()) if f.geom_type == bd.GeomType.CYLINDER)
    a = np.linspace(0, 2 * np.pi, 13)[:-1]
    z = np.array([0.5, 3.0, 9.5, 10.5, 15.0, 19.5])
    aa, zz = np.meshgrid(a, z)
    pts = np.column_stack([9.99 * np.cos(aa.ravel()), 9.99 * np.sin(aa.ravel()), zz.ravel()])
    surface = input_surface(inp)
    got = points_on_input(surface, raw_faces(part), np.full(len(pts), side), pts)
    assert np.array_equal(got, pts[:, 2] < 10)  # by hand
    on_surface = np.column_stack([10 * np.cos(aa.ravel()), 10 * np.sin(aa.ravel()), zz.ravel()])
    assert np.array_equal(got, _classified_on(inp, on_surface))
    # the checker judges the face as a whole: partly cut is cut (its rules then apply to all of it)
    assert surface.cover(raw_faces(part)[side], part.faces()[side].area).cut_area > 0


def test_thin_samples_on_the_cut_half_are_not_inherited():
    """The thin plate (2 mm, tau 3 mm) is thin on its top and bottom faces.  Where the input is the plate alone
    (x < 20) that is inherited; on the cut half the input is 20 mm thick below the block and the top face is
    cut: not inherited.  By hand: share 1600 / 1840 of the area, inherited 800 / 1840 (2000 samples: s.e. 1.1
    points); the same samples attributed by the solid classifier give the same record."""
    plate, block, inp = _plate_under_block()
    rep = thin_material([plate, block], inp, tau=3.0)
    part = rep.parts[0]
    assert part.share == pytest.approx(1600 / 1840, abs=0.035)
    assert part.inherited == pytest.approx(800 / 1840, abs=0.035)
    v, t, _ = merged_tessellation(plate, 1e-3 * plate.bounding_box().diagonal)
    brute = thin_rule([(v, t, lambda pts, _tri: _classified_on(inp, pts))], inp, 3.0)
    assert brute.parts[0].inherited == part.inherited and brute.parts[0].share == part.share


@pytest.fixture(scope="module")
def held_post():
    """(post, input shape) of joint_post4_held (R 3): side faces part stock, part the beams' shoulders."""
    from core.joints.gallery import joint_post4_held
    from core.joints.held_node import held_node_parts
    from core.joints.members import joint_from_members

    joint = joint_from_members(joint_post4_held())
    node = held_node_parts(joint, 6.0, 3.0, 0.0)
    return node.parts[node.held], joint.shape


def _on_own_face(post: bd.Solid, faces: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Each point moved onto its own face by BRepExtrema (a triangulation's point lies off a curved face)."""
    raw = raw_faces(post)
    out = []
    for k, p in zip(faces.tolist(), pts):
        d = BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, p))).Vertex(), raw[k])
        out.append(d.PointOnShape2(1).Coord())
    return np.array(out)


@pytest.mark.parametrize("rel_deflection", [1e-3, 5e-3])
def test_real_post_attribution_agrees_with_the_classifier(held_post, rel_deflection):
    post, inp = held_post
    v, t, owner = merged_tessellation(post, rel_deflection * post.bounding_box().diagonal)
    pts, _, _, tri = surface_samples(v, t, 600, seed=2)
    got = points_on_input(input_surface(inp), raw_faces(post), owner[tri], pts)
    brute = _classified_on(inp, _on_own_face(post, owner[tri], pts))
    assert np.array_equal(got, brute)
    mixed = [k for k in np.unique(owner[tri]) if 0 < got[owner[tri] == k].sum() < (owner[tri] == k).sum()]
    assert len(mixed) >= 2  # faces with samples on both their stock and their cut part


def test_real_post_record_does_not_depend_on_meshes_made_before(held_post):
    from core.geometry.tessellation import part_meshes

    post, inp = held_post
    part = bd.Shape.cast(BRepBuilderAPI_Copy(post.wrapped, True, False).Shape())  # its own triangulations
    meshes = part_meshes([part])
    tau = 0.08 * inp.bounding_box(optimal=False).diagonal  # 47 mm: the walls beside the mortises are thin
    fresh = thin_material([part], inp, tau, meshes=meshes).to_dict()
    for deflection in (0.05, 3.0):
        BRepMesh_IncrementalMesh(part.wrapped, deflection, False, 0.5, False)
        assert thin_material([part], inp, tau, meshes=meshes).to_dict() == fresh
    assert fresh["parts"][0]["share"] > 0  # the record has thin samples to attribute


def test_per_point_answer_agrees_with_the_checker_on_whole_faces():
    """On every face the checker finds wholly on or wholly off the input (a sphere's cap and its cut disc, the
    plate and block's faces), every point of the face gets that answer."""
    plate, block, inp = _plate_under_block()
    ball = bd.Solid.make_sphere(20)
    cap = (ball & bd.Solid.make_box(60, 60, 30).moved(bd.Location((-30, -30, 5)))).solids()[0]
    for part, shape in ((plate, inp), (block, inp), (cap, ball)):
        surface = input_surface(shape)
        v, t, owner = merged_tessellation(part, 1e-3 * part.bounding_box().diagonal)
        pts, _, _, tri = surface_samples(v, t, 400, seed=5)
        got = points_on_input(surface, raw_faces(part), owner[tri], pts)
        for k, f in enumerate(raw_faces(part)):
            cover = surface.cover(f, part.faces()[k].area)
            mine = got[owner[tri] == k]
            if cover.cut_region is None and len(mine):
                assert (mine == (cover.cut_area == 0.0)).all(), (k, cover.cut_area)
        assert got.any() and not got.all()
