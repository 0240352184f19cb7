"""Contact detection on real B-rep geometry (build123d), part loading and overlap checks."""

from __future__ import annotations

import numpy as np
import pytest
import build123d as bd

from core.contacts.overlap import overlap_volumes
from core.contacts.planar import detect_contacts
from core.errors import InputError
from core.io.parts import load_parts
from tests.assemblies import box, random_rotation, round_peg, transformed, Built


def _hull_set(points) -> set[tuple[float, ...]]:
    return {tuple(np.round(p, 6)) for p in np.asarray(points)}


def test_two_boxes_face_to_face():
    lower = box((0, 0, 0), (10, 10, 10))
    upper = box((2, 3, 10), (14, 8, 20))  # overlap of the faces: x 2..10, y 3..8
    det = detect_contacts([lower, upper])
    c = det.contacts
    assert len(c) == 4 and len(det.regions) == 1
    assert np.all(c.part_i == 0) and np.all(c.part_j == 1)
    # normal from part j (upper) into part i (lower): the upper box's outward bottom normal
    assert np.allclose(c.normals, [0, 0, -1])
    assert _hull_set(c.positions) == {(2, 3, 10), (10, 3, 10), (10, 8, 10), (2, 8, 10)}
    assert det.regions[0]["area"] == pytest.approx(40.0)
    assert det.unsupported == []
    # the other part order flips the pair and the normal, never the geometry
    det2 = detect_contacts([upper, lower])
    assert np.all(det2.contacts.part_i == 0) and np.allclose(det2.contacts.normals, [0, 0, 1])
    assert _hull_set(det2.contacts.positions) == _hull_set(c.positions)


def test_boxes_touching_only_along_an_edge_give_no_contact():
    # coplanar opposite faces that share only an edge: not an area contact (an edge has no single normal)
    a = box((0, 0, 0), (10, 10, 10))
    b = box((10, 0, 10), (20, 10, 20))
    det = detect_contacts([a, b])
    assert len(det.contacts) == 0


def test_face_with_hole():
    plate = box((0, 0, 0), (20, 20, 5)) - box((6, 6, 0), (14, 14, 5))
    cover = box((0, 0, 5), (20, 20, 8))
    det = detect_contacts([plate, cover])
    assert len(det.regions) == 1
    region = det.regions[0]
    assert region["area"] == pytest.approx(400 - 64)
    assert _hull_set(region["points"]) == {(0, 0, 5), (20, 0, 5), (20, 20, 5), (0, 20, 5)}


def test_round_hole_area_follows_the_circle():
    plate = box((0, 0, 0), (20, 20, 5)) - bd.Solid.make_cylinder(4, 5, bd.Plane(origin=(10, 10, 0)))
    cover = box((0, 0, 5), (20, 20, 8))
    det = detect_contacts([plate, cover])
    assert det.regions[0]["area"] == pytest.approx(400 - np.pi * 16, rel=1e-3)
    assert len(det.contacts) == 4


def test_l_shaped_non_convex_overlap():
    ell = box((0, 0, 0), (20, 8, 5)) + box((0, 0, 0), (8, 20, 5))
    top = box((-5, -5, 5), (25, 25, 9))
    det = detect_contacts([ell, top])
    assert len(det.regions) == 1
    assert det.regions[0]["area"] == pytest.approx(20 * 8 + 8 * 12)
    # hull of the L: its reflex corner (8, 8) is not a hull vertex
    assert _hull_set(det.regions[0]["points"]) == {(0, 0, 5), (20, 0, 5), (20, 8, 5), (8, 20, 5), (0, 20, 5)}


def test_overlap_in_two_pieces_gives_two_regions():
    base = box((0, 0, 0), (30, 10, 5))
    bridge = box((0, 0, 5), (30, 10, 10)) - box((10, 0, 5), (20, 10, 7))  # two feet on the base
    det = detect_contacts([base, bridge])
    assert len(det.regions) == 2
    assert sorted(r["area"] for r in det.regions) == pytest.approx([100.0, 100.0])
    assert set(det.contacts.region.tolist()) == {0, 1}


def test_gap_option():
    a = box((0, 0, 0), (10, 10, 10))
    b = box((0, 0, 10.1), (10, 10, 20))
    assert len(detect_contacts([a, b]).contacts) == 0
    assert len(detect_contacts([a, b], gap=0.05).contacts) == 0
    det = detect_contacts([a, b], gap=0.2)
    assert len(det.contacts) == 4
    assert det.regions[0]["separation"] == pytest.approx(0.1)
    # contact points sit half way across the gap
    assert np.allclose(det.contacts.positions[:, 2], 10.05)
    with pytest.raises(InputError):
        detect_contacts([a, b], gap=-1.0)


def test_same_normal_faces_are_not_contacts():
    # side by side boxes: their top faces are coplanar with the same normal
    a = box((0, 0, 0), (10, 10, 10))
    b = box((10, 0, 0), (20, 10, 10))
    det = detect_contacts([a, b])
    assert len(det.regions) == 1 and np.allclose(det.contacts.normals, [-1, 0, 0])


def test_step_round_trip_gives_the_same_contacts(tmp_path):
    rot = random_rotation(11)
    parts = [
        box((0, 0, 0), (20, 20, 5)) - bd.Solid.make_cylinder(4, 5, bd.Plane(origin=(10, 10, 0))),
        box((0, 0, 5), (20, 20, 8)),
        box((5, 5, 8), (12, 25, 15)),
    ]
    for k, p in enumerate(parts):
        p.label = f"p{k}"
    built = transformed(Built(parts, None, {}), rotation=rot, translation=(3e4, -1e4, 2e4))
    before = detect_contacts(built.solids)
    path = tmp_path / "parts.step"
    bd.export_step(bd.Compound(children=built.solids, label="asm"), str(path))
    loaded = load_parts([path])
    assert [p.label for p in loaded] == ["p0", "p1", "p2"]
    after = detect_contacts([p.solid for p in loaded])
    assert len(after.contacts) == len(before.contacts) == 8
    assert before.pair_counts() == after.pair_counts()
    assert np.allclose(np.sort(before.contacts.positions, axis=0), np.sort(after.contacts.positions, axis=0), atol=1e-6)
    assert np.allclose(np.sort(before.contacts.normals, axis=0), np.sort(after.contacts.normals, axis=0), atol=1e-9)


def test_curved_touching_faces_are_reported():
    built = round_peg()
    det = detect_contacts(built.solids)
    assert len(det.unsupported) == 1
    u = det.unsupported[0]
    assert (u["part_i"], u["part_j"]) == (0, 1)
    assert u["surface_i"] == "cylinder" and u["surface_j"] == "cylinder"
    assert np.hypot(u["location"][0], u["location"][1]) == pytest.approx(8.0, abs=1e-5)
    assert 15.0 - 1e-6 <= u["location"][2] <= 30.0 + 1e-6
    # the peg's end face on the hole's floor is still a planar contact
    assert len(det.regions) == 1 and det.regions[0]["area"] == pytest.approx(np.pi * 64, rel=1e-3)


def test_cut_sphere_has_no_curved_contact():
    # hemispheres share only the equator edge: same normals there, not a contact
    sphere = bd.Solid.make_sphere(20)
    half = box((-30, -30, 0), (30, 30, 30))
    top, bottom = sphere & half, sphere - half
    det = detect_contacts([top.solids()[0], bottom.solids()[0]])
    assert det.unsupported == []
    assert len(det.regions) == 1 and det.regions[0]["area"] == pytest.approx(np.pi * 400, rel=1e-3)


def test_ball_on_a_plane_touching_at_a_point_is_reported():
    ball = bd.Solid.make_sphere(5).moved(bd.Location((0, 0, 15)))
    slab = box((-10, -10, 0), (10, 10, 10))
    det = detect_contacts([ball, slab])
    assert len(det.unsupported) == 1 and det.unsupported[0]["surface_i"] == "sphere"
    assert det.unsupported[0]["location"] == pytest.approx([0, 0, 10], abs=1e-6)


@pytest.mark.parametrize("case", ["cylinder_on_plane", "cylinder_on_cylinder", "ball_on_ball", "torus_on_plane"])
def test_tangent_curved_contacts_are_reported(case):
    # point and line contacts fall between mesh nodes: found by the Newton refinement
    slab = box((-40, -40, 0), (40, 40, 10))
    if case == "cylinder_on_plane":
        parts, where = (
            [bd.Solid.make_cylinder(5, 20, bd.Plane(origin=(0, -10, 15), z_dir=(0, 1, 0))), slab],
            (0, None, 10),
        )
    elif case == "cylinder_on_cylinder":
        parts = [
            bd.Solid.make_cylinder(5, 20, bd.Plane(origin=(0, -10, 15), z_dir=(0, 1, 0))),
            bd.Solid.make_cylinder(5, 20, bd.Plane(origin=(10, -10, 15), z_dir=(0, 1, 0))),
        ]
        where = (5, None, 15)
    elif case == "ball_on_ball":
        parts, where = [bd.Solid.make_sphere(5), bd.Solid.make_sphere(5).moved(bd.Location((6, 8, 0)))], (3, 4, 0)
    else:
        parts, where = [bd.Solid.make_torus(20, 5).moved(bd.Location((0, 0, 15))), slab], (None, None, 10)
    det = detect_contacts(parts)
    assert len(det.unsupported) == 1, det.unsupported
    loc = det.unsupported[0]["location"]
    for got, want in zip(loc, where):
        if want is not None:
            assert got == pytest.approx(want, abs=1e-6)
    # lifted by 0.1 mm: no contact, unless the gap allows it
    lifted = [
        parts[0].moved(bd.Location((0, 0, 0.1)))
        if case != "cylinder_on_cylinder"
        else parts[0].moved(bd.Location((-0.1, 0, 0))),
        parts[1],
    ]
    assert detect_contacts(lifted).unsupported == []
    assert len(detect_contacts(lifted, gap=0.2).unsupported) == 1


def test_ball_in_a_socket_of_the_same_sphere_is_reported():
    # one sphere, normals on opposite sides: the same-surface shortcut must not skip it
    ball = bd.Solid.make_sphere(5).moved(bd.Location((0, 0, 10)))
    block = box((-10, -10, 0), (10, 10, 10)) - ball
    det = detect_contacts([ball, block.solids()[0]])
    assert len(det.unsupported) == 1
    assert {det.unsupported[0]["surface_i"], det.unsupported[0]["surface_j"]} == {"sphere"}


def test_teeth_parts_of_a_sphere_have_no_curved_contact():
    from tests.assemblies import three_part_sphere

    det = detect_contacts(three_part_sphere().solids)
    assert det.unsupported == []
    assert det.pair_counts() and all(k[0] < k[1] for k in det.pair_counts())


def test_overlap_volumes():
    a = box((0, 0, 0), (10, 10, 10))
    b = box((10, 0, 0), (20, 10, 10))  # touching
    c = box((5, 5, 5), (15, 15, 15))  # overlaps both
    assert overlap_volumes([a, b]) == []
    found = overlap_volumes([a, b, c])
    assert [(i, j) for i, j, _ in found] == [(0, 2), (1, 2)]
    assert found[0][2] == pytest.approx(125.0)


def test_overlap_volumes_with_curved_faces():
    block = box((-20, -20, 0), (20, 20, 30)) - bd.Solid.make_cylinder(8, 15, bd.Plane(origin=(0, 0, 15)))
    fitting = bd.Solid.make_cylinder(8, 25, bd.Plane(origin=(0, 0, 15)))
    # the hole's wall is concave: its mesh pokes into the peg's mesh, the exact boolean decides
    assert overlap_volumes([fitting, block]) == []
    fat = bd.Solid.make_cylinder(8.5, 25, bd.Plane(origin=(0, 0, 15)))
    found = overlap_volumes([fat, block])
    assert len(found) == 1 and found[0][2] == pytest.approx(np.pi * (8.5**2 - 64) * 15, rel=1e-6)


def test_load_parts_labels_and_objects(tmp_path):
    import cadquery as cq

    a, b = box((0, 0, 0), (1, 1, 1)), box((1, 0, 0), (2, 1, 1))
    a.label, b.label = "left", "right"
    named = tmp_path / "named.step"
    bd.export_step(bd.Compound(children=[a, b], label="asm"), str(named))
    unnamed = tmp_path / "unnamed.step"
    bd.export_step(bd.Compound([box((0, 0, 0), (1, 1, 1)), box((1, 0, 0), (2, 1, 1))]), str(unnamed))
    brep = tmp_path / "one.brep"
    bd.export_brep(box((0, 0, 5), (1, 1, 6)), str(brep))
    parts = load_parts([named, unnamed, brep])
    assert [p.label for p in parts] == ["left", "right", "part 3", "part 4", "part 5"]
    assert parts[0].source == str(named)
    assert all(isinstance(p.solid, bd.Solid) for p in parts)
    asm = cq.Assembly(name="top")
    asm.add(cq.Workplane().box(1, 1, 1), name="cq box", loc=cq.Location((5, 0, 0)))
    objs = load_parts(
        [asm, cq.Workplane().box(2, 2, 2), b.wrapped, bd.Compound(children=[a]), cq.Solid.makeBox(1, 1, 1)]
    )
    assert [p.label for p in objs] == ["cq box", "part 2", "part 3", "left", "part 5"]
    assert objs[0].solid.center().X == pytest.approx(5.0)


def test_load_parts_refuses_an_inside_out_solid():
    solid = box((0, 0, 0), (1, 1, 1))
    inside_out = bd.Solid(solid.wrapped.Reversed())
    with pytest.raises(InputError, match="not a valid closed solid"):
        load_parts([inside_out])


@pytest.mark.parametrize("kind", ["missing", "garbage", "extension", "no_solid", "folder", "object", "empty"])
def test_load_parts_bad_input(tmp_path, kind):
    if kind == "missing":
        arg = [tmp_path / "nope.step"]
    elif kind == "garbage":
        (tmp_path / "bad.step").write_text("this is not STEP")
        arg = [tmp_path / "bad.step"]
    elif kind == "extension":
        (tmp_path / "parts.txt").write_text("x")
        arg = [tmp_path / "parts.txt"]
    elif kind == "no_solid":
        bd.export_step(bd.Face.make_rect(5, 5), str(tmp_path / "face.step"))
        arg = [tmp_path / "face.step"]
    elif kind == "folder":
        arg = [tmp_path]
    elif kind == "object":
        arg = [42]
    else:
        arg = []
    with pytest.raises(InputError) as err:
        load_parts(arg)
    assert "\n" not in str(err.value) and len(str(err.value)) > 10


from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402


@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    w=st.floats(2, 20),
    d=st.floats(2, 20),
    dx=st.floats(-25, 25),
    dy=st.floats(-25, 25),
    seed=st.integers(0, 1000),
    scale=st.sampled_from([1e-3, 1.0, 1e3]),
)
def test_random_stacked_boxes(w, d, dx, dy, seed, scale):
    """Overlap area and hull size of a box on a box, whatever the offset, rotation and scale."""
    lower = box((0, 0, 0), (10, 10, 10))
    upper = box((dx, dy, 10), (dx + w, dy + d, 15))
    ox = max(0.0, min(10, dx + w) - max(0, dx))
    oy = max(0.0, min(10, dy + d) - max(0, dy))
    moved = transformed(
        Built([lower, upper], None, {}), scale=scale, rotation=random_rotation(seed), translation=(scale * 1e3, 0, 0)
    )
    det = detect_contacts(moved.solids)
    sliver = det.tolerances.sliver / scale
    if min(ox, oy) > 2 * sliver:
        assert len(det.regions) == 1
        assert det.regions[0]["area"] == pytest.approx(ox * oy * scale**2, rel=1e-6)
        assert len(det.contacts) == 4
        # normal: the upper box's outward bottom normal, rotated with the model
        assert np.allclose(det.contacts.normals, random_rotation(seed) @ [0, 0, -1], atol=1e-9)
    elif min(ox, oy) < 0.5 * sliver:
        assert len(det.regions) == 0


@pytest.mark.parametrize("packed", [True, False])
def test_plane_clusters_join_neighbouring_cells_only(packed, monkeypatch):
    """Keys within h (max norm) share a cluster, chains of such keys too, far keys do not; the same
    with the int64 row codes and with the row-sorting fallback."""
    from core.contacts import matching

    if not packed:
        monkeypatch.setattr(matching, "_MAX_CODE", 1.0)
    h = 1e-3
    keys = np.array(
        [
            [0.1, 0.2, 0.3, 0.4],
            [0.1 + 0.5 * h, 0.2, 0.3, 0.4],  # next to key 0
            [0.1 + 1.4 * h, 0.2 - 0.9 * h, 0.3, 0.4],  # next to key 1: a chain
            [0.1, 0.2, 0.3, 0.4 + 5 * h],  # same plane normal, far offset
            [-0.5, 0.2, 0.3, 0.4],
        ]
    )
    labels = matching._clusters(keys, h)
    assert labels[0] == labels[1] == labels[2]
    assert len({labels[0], labels[3], labels[4]}) == 3
    # against a dense reference: cells joined when their indices differ by at most 1 on every axis
    from scipy.sparse.csgraph import connected_components

    many = np.random.default_rng(3).random((400, 4))
    cells = np.floor(many / 0.08).astype(int)  # 0.08: 219 clusters of 400 keys, chains among them
    near = np.all(np.abs(cells[:, None, :] - cells[None, :, :]) <= 1, axis=2)
    want = connected_components(near, directed=False)[1]
    got = matching._clusters(many, 0.08)
    assert np.array_equal(got[:, None] == got[None, :], want[:, None] == want[None, :])
