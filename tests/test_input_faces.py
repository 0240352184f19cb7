"""The cnc3 checker's input-face test (core.fabrication.input_faces, docs/design.md section 6): how much of a
part's face lies off the input's surface, exact and independent of any triangulation on the part.

Checked against hand-computed areas (a post whose side face a beam's section meets), against a brute-force
sampler that shares nothing with it (a (u, v) grid on the face, each point's distance to the input's faces by
build123d / BRepExtrema), and on a real joint's post (joint_post4_held) meshed at several deflections first.
"""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
import pytest
import shapely
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.TopAbs import TopAbs_IN
from OCP.gp import gp_Pnt2d

from core.fabrication import check_part
from core.fabrication.input_faces import InputSurface
from core.fabrication.part_geometry import COS_TOL, LENGTH_TOL_REL, part_geometry
from core.fabrication.probes import bbox_diagonal, face_area
from core.geometry.topology import raw_faces

POST = (40.0, 40.0, 100.0)  # mm, centred at the origin: its +x side face is x = 20


def _t_joint(beam: bd.Solid) -> tuple[bd.Solid, bd.Solid]:
    """(post, input): the input is the post with a beam standing on its +x side face."""
    post = bd.Solid.make_box(*POST).moved(bd.Location((-20, -20, -50)))
    return post, post.fuse(beam).clean()


def _square_beam(side: float) -> bd.Solid:
    return bd.Solid.make_box(40, side, side).moved(bd.Location((20, -side / 2, 10 - side / 2)))


def _round_beam(radius: float) -> bd.Solid:
    return bd.Solid.make_cylinder(radius, 40, bd.Plane((20, 0, 10), z_dir=(1, 0, 0)))


def _surface(inp) -> InputSurface:
    return InputSurface(raw_faces(inp), LENGTH_TOL_REL * bbox_diagonal(inp.wrapped), COS_TOL)


def _side_face(part) -> int:
    """Index of the part's face in the plane x = 20 (the one the beam meets)."""
    return next(k for k, f in enumerate(part.faces()) if abs(f.center().X - 20) < 1e-9 and abs(f.normal_at().X) > 0.5)


@pytest.mark.parametrize(
    ("beam", "cut", "rim"),
    [
        (_square_beam(6.0), 36.0, 24.0),
        (_square_beam(20.0), 400.0, 80.0),
        (_round_beam(5.0), math.pi * 25.0, math.pi * 10),
    ],
)
def test_post_side_face_is_cut_exactly_where_the_beam_meets_it(beam, cut, rim):
    """cut: the beam's section (mm^2), exact to the stated slack: the boundaries' chord error (tol) along the
    cut region's rim (mm)."""
    post, inp = _t_joint(beam)
    surface = _surface(inp)
    covers = [surface.cover(f, face_area(f)) for f in raw_faces(post)]
    side = _side_face(post)
    assert abs(covers[side].cut_area - cut) <= LENGTH_TOL_REL * bbox_diagonal(inp.wrapped) * rim
    assert covers[side].cut_region is not None  # partly on the input's surface
    assert all(c.cut_area == 0.0 for k, c in enumerate(covers) if k != side)
    # the beam's end face on the post lies inside the input: wholly cut; its other faces wholly input
    beam_covers = [surface.cover(f, face_area(f)) for f in raw_faces(beam)]
    end = _side_face(beam)
    assert beam_covers[end].cut_area == pytest.approx(beam.faces()[end].area, rel=1e-12)
    assert beam_covers[end].cut_region is None
    assert all(c.cut_area == 0.0 for k, c in enumerate(beam_covers) if k != end)


def _grid_off_input(face, inp, tol: float, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Brute force: (points (m, 3), off (m,) bool, cell area mm^2) for the centres of an n x n (u, v) grid that
    the face's own 2D classifier puts inside it, off = farther than tol from every face of the input."""
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face.wrapped)
    fclass = BRepTopAdaptor_FClass2d(face.wrapped, 1e-9)
    surf = BRepAdaptor_Surface(face.wrapped)
    boundary = bd.Compound(inp.faces())
    pts, off = [], []
    for u in u0 + (np.arange(n) + 0.5) / n * (u1 - u0):
        for v in v0 + (np.arange(n) + 0.5) / n * (v1 - v0):
            if fclass.Perform(gp_Pnt2d(float(u), float(v))) != TopAbs_IN:
                continue
            p = np.array(surf.Value(float(u), float(v)).Coord())
            pts.append(p)
            off.append(boundary.distance_to(bd.Vector(*p)) > tol)
    return np.array(pts), np.array(off), (u1 - u0) * (v1 - v0) / n**2


def _agrees_with_brute_force(face, inp, n: int) -> None:
    """The cover's verdict point by point and its cut area against the grid's (the grid's area error is at
    most the cells that the cut region's boundary runs through)."""
    tol = LENGTH_TOL_REL * bbox_diagonal(inp.wrapped)
    cover = _surface(inp).cover(face.wrapped, face.area)
    pts, off, cell = _grid_off_input(face, inp, tol, n)
    assert len(pts) > 0.5 * n * n
    if cover.cut_region is None:  # wholly cut or wholly input: every point says so
        assert off.all() if cover.cut_area > 0 else not off.any()
        return
    o, x, y = cover.frame
    xy = np.column_stack([(pts - o) @ x, (pts - o) @ y])
    inside = shapely.contains_xy(cover.cut_region, xy[:, 0], xy[:, 1])
    edge = shapely.distance(cover.cut_region.boundary, shapely.points(xy)) < math.sqrt(2 * cell)
    assert np.array_equal(inside[~edge], off[~edge])
    assert off.any() and not off.all()
    assert abs(off.sum() * cell - cover.cut_area) <= edge.sum() * cell


@pytest.mark.parametrize("beam", [_square_beam(20.0), _round_beam(5.0)])
def test_hand_built_cover_agrees_with_brute_force(beam):
    post, inp = _t_joint(beam)
    face = post.faces()[_side_face(post)]
    _agrees_with_brute_force(face, inp, 40)


@pytest.fixture(scope="module")
def held_post():
    """(post, input shape): the held post of joint_post4_held, its side faces part input, part the beams'
    shoulders (inside the beams' sections: cut)."""
    from core.joints.gallery import joint_post4_held
    from core.joints.held_node import held_node_parts
    from core.joints.members import joint_from_members

    joint = joint_from_members(joint_post4_held())
    node = held_node_parts(joint, 6.0, 3.0, 0.0)
    return node.parts[node.held], joint.shape


def test_real_joint_cover_agrees_with_brute_force(held_post):
    post, inp = held_post
    surface = _surface(inp)
    mixed = [f for f in post.faces() if surface.cover(f.wrapped, f.area).cut_region is not None]
    assert len(mixed) == 4  # the four side faces a beam meets
    for face in mixed[:2]:
        _agrees_with_brute_force(face, inp, 24)
    whole = next(f for f in post.faces() if surface.cover(f.wrapped, f.area).cut_region is None)
    _agrees_with_brute_force(whole, inp, 8)


@pytest.mark.parametrize("deflection", [None, 0.05, 0.5, 5.0])
def test_verdict_does_not_depend_on_meshes_made_before(deflection):
    """The whole check_part record, on a fresh part and after meshing it coarse or fine: the same.  (Before,
    7 samples of the triangulation on a face decided: the 36 mm^2 cut area on the post's 4000 mm^2 side face
    was found or not, depending on that mesh.)"""
    post, inp = _t_joint(_square_beam(6.0))
    setups = [[1, 0, 0], [-1, 0, 0], [0, 0, 1]]
    fresh = check_part(bd.Solid.make_box(*POST).moved(bd.Location((-20, -20, -50))), inp, setups, 3.0).to_dict()
    if deflection is not None:
        BRepMesh_IncrementalMesh(post.wrapped, deflection, False, 0.5, False)
    res = check_part(post, inp, setups, 3.0)
    assert res.to_dict() == fresh
    side = res.faces[_side_face(post)]
    assert (side.kind, side.setup, side.reachable) == ("floor", 0, True)
    assert side.area == pytest.approx(36.0, rel=1e-5)
    assert res.cut_area == pytest.approx(36.0, rel=1e-5)


def test_real_joint_verdict_does_not_depend_on_meshes(held_post):
    post, inp = held_post
    unmeshed = bd.Shape.cast(BRepBuilderAPI_Copy(post.wrapped, True, False).Shape())  # geometry copied, no mesh
    fresh = [g.cut_area for g in part_geometry(unmeshed, inp, 3.0).faces]
    for deflection in (0.05, 2.0):
        BRepMesh_IncrementalMesh(post.wrapped, deflection, False, 0.5, False)
        assert [g.cut_area for g in part_geometry(post, inp, 3.0).faces] == fresh


def test_checker_beside_the_other_checks_gives_the_serial_record(held_post):
    """check_assembly in a child forked after the held node's parallel booleans (core.side_process.SideTask,
    as core.joints.held_design runs it): the same record as in the parent, not a fallback."""
    from core.fabrication.cnc3 import check_assembly
    from core.side_process import SideTask

    post, inp = held_post
    setups = [[[1, 0, 0], [0, 1, 0]]]
    task = SideTask(check_assembly, [post], inp, setups, 3.0, 0.0)
    forked = task.proc is not None  # two cores: a child; one core: the parent computes it by design
    assert task.result().to_dict() == check_assembly([post], inp, setups, 3.0).to_dict()
    assert task.from_child == forked


def test_planar_face_on_an_input_plane_stored_as_a_spline_is_input():
    """An input whose faces are B-splines (as STEP from other systems gives planes): the part's planar faces
    on them are input faces, its face inside the input is cut."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    box = bd.Solid.make_box(10, 10, 10)
    spline_box = bd.Solid(BRepBuilderAPI_NurbsConvert(box.wrapped, True).Shape())
    assert all(f.geom_type != bd.GeomType.PLANE for f in spline_box.faces())
    half = bd.Solid.make_box(10, 10, 4)
    surface = _surface(spline_box)
    cut = [surface.cover(f.wrapped, f.area).cut_area for f in half.faces()]
    top = next(k for k, f in enumerate(half.faces()) if abs(f.center().Z - 4) < 1e-9)
    assert cut[top] == pytest.approx(100.0)
    assert all(c == 0.0 for k, c in enumerate(cut) if k != top)
