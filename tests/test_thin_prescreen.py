"""The thin-material pre-screen (core/realize/thin_prescreen.py), the cone centre moved off slivers, and
island contact areas from shared faces (core/realize/island_contacts.py).  Hand-made boxes, whose thin
shares and contact areas are counted by hand."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

import core
from core.errors import InputError
from core.fabrication.thickness import default_tau
from core.joints.members import Member, joint_from_members
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere
from core.realize import RealizationError, realize
from core.realize import split_steps
from core.realize.fabrication import face_sample, plane_key_faces
from core.realize.island_contacts import IslandContacts
from core.realize.thin_prescreen import sliver_free_centre, thin_prescreen

BOX = (100.0, 60.0, 60.0)
DIRS = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])  # one cone plane x = centre_x


def _box(x0, y0, z0, x1, y1, z1) -> bd.Solid:
    return bd.Solid.make_box(x1 - x0, y1 - y0, z1 - z0).moved(bd.Location((x0, y0, z0)))


def _bare(centre) -> tuple[InterfaceModel, object]:
    part = cone_partition(DIRS, centre)
    return InterfaceModel(
        DIRS,
        ReferenceSphere(np.asarray(centre, float), 5.0),
        [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    ), part


def test_a_plane_0_02_mm_from_a_face_is_refused_before_any_boolean(monkeypatch):
    box = _box(0, 0, 0, *BOX)
    tau = default_tau(box.bounding_box().diagonal)  # 2.62 mm
    model, part = _bare([BOX[0] - 0.02, 30.0, 30.0])  # part 1 (+x) would be a 0.02 mm slab
    pre = thin_prescreen(box, model, part, tau)
    # by hand: the slab is thin everywhere but on its 0.02 mm rim (4.8 of 7204.8 mm^2); the rest is a box
    assert pre.report.parts[0].share >= 0.99 and pre.report.parts[0].min_thickness == pytest.approx(0.02, abs=1e-6)
    assert pre.report.parts[1].share == 0.0 and pre.fails

    def no_split(*args, **kwargs):
        raise AssertionError("the B-rep split ran for a candidate the pre-screen refuses")

    monkeypatch.setattr(split_steps, "split_shape", no_split)
    with pytest.raises(RealizationError, match="predicted on a mesh split"):
        realize(box, model)


def test_the_final_rule_agrees_with_the_prescreen_on_the_slab():
    box = _box(0, 0, 0, *BOX)
    model, _ = _bare([BOX[0] - 0.02, 30.0, 30.0])
    real = realize(box, model, allow_thin=True, thin_repairs=0, motion_check=False)
    thin = real.checks["thickness"]
    assert not thin["ok"] and thin["thin_parts"] == [1] and thin["parts"][0]["share"] >= 0.99
    assert real.checks["thin_prescreen"]["ran"] is False  # allow_thin: only the final rule reports


def test_the_centre_moves_so_no_slab_is_left():
    box = _box(0, 0, 0, *BOX)
    tau = default_tau(box.bounding_box().diagonal)
    bad, good = np.array([BOX[0] - 0.02, 30.0, 30.0]), np.array([50.0, 30.0, 30.0])
    centre, tried = sliver_free_centre(box, DIRS, [bad, good], tau)
    assert np.array_equal(centre, good) and [t["bare_cones_thin"] for t in tried] == [True, False]
    real = realize(box, _bare(centre)[0], motion_check=False)
    assert real.checks["thickness"]["ok"]
    assert min(p.bounding_box().size.X for p in real.parts) == pytest.approx(50.0, abs=1e-6)


def _brute_contact(a: bd.Solid, b: bd.Solid, tol: float) -> float:
    """The old rule: a's faces whose sample point lies within tol of b's boundary (BRepExtrema)."""
    shell = bd.Compound(b.faces())
    return sum(
        s[1] for f in a.faces() if (s := face_sample(f)) is not None and shell.distance_to(bd.Vector(*s[0])) <= tol
    )


def test_island_contact_areas_from_shared_faces():
    island = _box(0, 0, 0, 10, 10, 10)
    whole = _box(10, 0, 0, 20, 10, 10)  # shares the face x = 10 (100 mm^2)
    half = _box(0, 10, 0, 10, 20, 5)  # shares half the face y = 10 (a 10 x 5 face of its own)
    corner = _box(10, 10, 0, 20, 20, 10)  # touches the island along an edge only
    # the split's planes: x = 10, y = 10 (so the island's faces on them are cut faces)
    planes = [(np.array([1.0, 0.0, 0.0]), 10.0), (np.array([0.0, 1.0, 0.0]), 10.0)]
    is_cut = plane_key_faces(island, planes, 1e-6)
    got = IslandContacts(1e-6).areas(island, is_cut, [[island], [whole], [half, corner]], owner=0)
    # the island's y = 10 face is one 100 mm^2 face whose sample point may or may not lie on `half`;
    # the brute-force rule decides the same way
    want = [
        0.0,
        _brute_contact(island, whole, 1e-6),
        _brute_contact(island, half, 1e-6) + _brute_contact(island, corner, 1e-6),
    ]
    assert got == pytest.approx(want) and got[1] == pytest.approx(100.0)


def _flush_corner_post() -> list[Member]:
    """A 60 mm post held, two 60 mm beams flush with it along +x and +y at mid height (joint_post2 before
    it took a framer's proportions): no room to house the beams, so the cone partition makes it."""
    box = bd.Solid.make_box
    return [
        Member(box(60, 60, 400), "post", held=True),
        Member(box(300, 60, 60).moved(bd.Location((0, 0, 170))), "beam x"),
        Member(box(60, 300, 60).moved(bd.Location((0, 0, 170))), "beam y"),
    ]


def test_flush_corner_post_cnc3_is_made_without_allow_thin():
    members = _flush_corner_post()
    node = joint_from_members(members).node
    # at R 3 its beam tooth's half slab holds 5.83 mm of depth: walls 5.63 mm high < 2R, refused naming 2.8
    # (built before that rule, it had a 1.82 mm contact strip); at 2.8 every contact region is 2R wide
    with pytest.raises(InputError, match="--tool-radius 2.8 or less"):
        core.design(members, process="cnc3", tool_radius=3.0, clearance=0.2)
    result = core.design(members, process="cnc3", tool_radius=2.8, clearance=0.2)
    assert result.valid and result.report.planar_unique_coordinate_motion in (None, True)
    assert result.record["holding"]["min_section_width"] >= 2 * 2.8 - 1e-6
    assert result.record["members"]["housing"].startswith("not housed: the held member is too narrow")
    assert result.record["thin_material"]["ok"] and not result.record["inputs"]["allow_thin"]
    assert result.labels == [m.label for m in members]
    # the diagonal cone plane ran through the post's edge at the node: the centre moved along beam x
    centre = np.array(result.record["sphere"]["center"])
    assert centre[0] > node[0] + 30 and centre[1:] == pytest.approx(node[1:])
    assert sum(p.volume for p in result.parts) < result.shape.volume  # the clearance gaps
