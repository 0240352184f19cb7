"""The cnc3 cuttability checker (core.fabrication) on hand-built parts with answers worked out by
hand, and on a realized design.  Tool radius R = 3 mm throughout; blocks are centred on the origin."""

from __future__ import annotations

import json
import math

import build123d as bd
import numpy as np
import pytest
from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert, BRepBuilderAPI_Transform
from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec

from core.errors import InputError
from core.fabrication import check_assembly, check_part, propose_setups

R = 3.0
Z = [0.0, 0.0, 1.0]


def box(x0, x1, y0, y1, z0, z1) -> bd.Part:
    """An axis-aligned box from its extents (mm)."""
    return bd.Pos((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2) * bd.Box(x1 - x0, y1 - y0, z1 - z0)


BLOCK = box(-30, 30, -30, 30, -15, 15)


def pocket_part(corner_radius: float | None = None) -> bd.Part:
    """BLOCK with a 30 x 20 x 10 pocket from the top; its four vertical corners sharp or rounded."""
    cutter = box(-15, 15, -10, 10, 5, 15.5)
    if corner_radius is not None:
        cutter = bd.fillet(cutter.edges().filter_by(bd.Axis.Z), corner_radius)
    return BLOCK - cutter


def kinds(res) -> list[str]:
    return [f.kind for f in res.faces]


def test_pocket_with_sharp_corners_has_four_and_input_faces_are_not_counted():
    res = check_part(pocket_part(), BLOCK, [Z], R)
    assert not res.ok
    assert len(res.sharp_corners) == 4
    corners = sorted((round(c["p0"][0]), round(c["p0"][1])) for c in res.sharp_corners)
    assert corners == [(-15, -10), (-15, 10), (15, -10), (15, 10)]
    assert all({round(c["p0"][2]), round(c["p1"][2])} == {5, 15} for c in res.sharp_corners)
    # the six block faces (the top one with its hole) are the input's surface, never counted
    assert sorted(kinds(res)) == ["floor"] + ["input"] * 6 + ["wall"] * 4
    top = next(f for f in res.faces if f.kind == "input" and abs(f.area - (3600 - 600)) < 1e-6)
    assert top.setup is None
    assert res.cut_area == pytest.approx(2 * 30 * 10 + 2 * 20 * 10 + 30 * 20)
    assert res.cut_area_per_setup == pytest.approx([1600.0])
    assert res.uncuttable_area == 0 and res.unreachable_area == 0
    assert sum("sharp inside corner" in p for p in res.problems) == 4


def test_pocket_with_tool_radius_rounds_passes():
    res = check_part(pocket_part(R), BLOCK, [Z], R)
    assert res.ok, res.problems
    assert kinds(res).count("round") == 4 and not res.sharp_corners and not res.small_rounds
    d = res.to_dict()
    assert d["ok"] is True and len(d["faces"]) == len(res.faces)
    json.dumps(d, allow_nan=False)  # strictly finite


def test_pocket_with_rounds_below_the_tool_radius_fails():
    res = check_part(pocket_part(2.0), BLOCK, [Z], R)
    assert not res.ok
    assert len(res.small_rounds) == 4
    assert all(s["radius"] == pytest.approx(2.0) and s["setup"] == 0 for s in res.small_rounds)
    assert kinds(res).count("uncuttable") == 4
    assert res.uncuttable_area == pytest.approx(4 * (math.pi * 2.0 / 2) * 10, rel=1e-6)


def test_pocket_with_dogbones_passes():
    """Dogbones: at each sharp corner a hole of radius R whose axis sits R from the corner along the
    bisector, inside the pocket (the tool pushed into the corner until its edge passes through it).
    The hole meets the walls at convex edges; half of each hole's wall (180 deg of arc) is left."""
    part = pocket_part()
    for sx, sy in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
        c = np.array([15 * sx, 10 * sy]) - R * np.array([sx, sy]) / math.sqrt(2)
        part = part - bd.Pos(c[0], c[1], 10.25) * bd.Cylinder(R, 10.5)
    res = check_part(part, BLOCK, [Z], R)
    assert res.ok, res.problems
    assert not res.sharp_corners and not res.small_rounds
    assert sum(f.area for f in res.faces if f.kind == "round") == pytest.approx(4 * math.pi * R * 10, rel=1e-6)


@pytest.mark.parametrize("radius, ok", [(2.0, False), (R, True)])
def test_rounds_stored_as_splines_give_the_same_verdict(radius, ok):
    """The same pockets with every face converted to NURBS: planes are found as planes, the rounds'
    concave radius comes from the surface curvature instead of the cylinder's radius."""
    conv = BRepBuilderAPI_NurbsConvert(pocket_part(radius).wrapped, True)
    res = check_part(bd.Solid(conv.Shape()), BLOCK, [Z], R)
    assert res.ok is ok, res.problems
    assert len(res.small_rounds) == (0 if ok else 4)
    assert kinds(res).count("wall") == 4 + (4 if ok else 0)


def through_slot(width: float) -> bd.Part:
    """BLOCK with a slot `width` wide and 10 deep across it along y."""
    return BLOCK - box(-width / 2, width / 2, -31, 31, 5, 16)


@pytest.mark.parametrize("width, clearance, narrow", [(5.0, 0.0, True), (6.1, 0.0, False), (6.1, 0.2, True)])
def test_slot_narrower_than_two_radii_plus_clearance(width, clearance, narrow):
    res = check_part(through_slot(width), BLOCK, [Z], R, clearance)
    assert res.ok is not narrow
    assert len(res.narrow_slots) == (1 if narrow else 0)
    if narrow:
        assert res.narrow_slots[0]["width"] == pytest.approx(width)
    assert not res.sharp_corners and not res.thin_teeth


def tongue(width: float) -> bd.Part:
    """BLOCK whose top 10 mm are cut away but for a tongue `width` wide along y."""
    return BLOCK - box(-31, -width / 2, -31, 31, 5, 16) - box(width / 2, 31, -31, 31, 5, 16)


@pytest.mark.parametrize("width, thin", [(4.0, True), (8.0, False)])
def test_tongue_thinner_than_two_radii(width, thin):
    res = check_part(tongue(width), BLOCK, [Z], R)
    assert res.ok is not thin
    assert len(res.thin_teeth) == (1 if thin else 0)
    if thin:
        assert res.thin_teeth[0]["width"] == pytest.approx(width)


def test_between_means_along_the_normal_through_empty_space_or_material():
    """Back-to-back walls 4 mm apart whose projections do not overlap (a Z step) are no tooth; facing
    walls 4 mm apart that do not overlap (staggered tongues) are no slot."""
    step = BLOCK - box(2, 31, -31, 0, 5, 16) - box(-31, -2, 0, 31, 5, 16)
    res = check_part(step, BLOCK, [Z], R)
    assert not res.thin_teeth and not res.narrow_slots
    staggered = (BLOCK - box(-31, 31, -31, 31, 5, 16)) + box(-10, 0, -30, 0, 5, 15) + box(4, 14, 0, 30, 5, 15)
    res = check_part(staggered, BLOCK, [Z], R)
    assert not res.thin_teeth and not res.narrow_slots and res.ok, res.problems
    # the control: the same tongues side by side (overlapping along y) leave a 4 mm slot
    side = (BLOCK - box(-31, 31, -31, 31, 5, 16)) + box(-10, 0, -30, 0, 5, 15) + box(4, 14, -30, 0, 5, 15)
    res = check_part(side, BLOCK, [Z], R)
    assert [s["width"] for s in res.narrow_slots] == pytest.approx([4.0])


def chamfered() -> tuple[bd.Part, np.ndarray, float]:
    """BLOCK with its top +x edge cut off by a plane inclined 30 deg to the top face (from x = 20 on):
    the part, the cut face's outward normal and its area (10 mm / cos 30 deg by 60 mm)."""
    n = np.array([math.sin(math.radians(30)), 0.0, math.cos(math.radians(30))])
    part = bd.split(BLOCK, bd.Plane(origin=(20, 0, 15), z_dir=tuple(n)), keep=bd.Keep.BOTTOM)
    return part, n, 60.0 * 10.0 / math.cos(math.radians(30))


def test_inclined_cut_face_is_cuttable_only_along_its_normal():
    part, n, area = chamfered()
    res = check_part(part, BLOCK, [Z], R)
    assert not res.ok and res.uncuttable_area == pytest.approx(area)
    face = next(f for f in res.faces if f.kind == "uncuttable")
    assert "30.00 deg" in face.note
    res = check_part(part, BLOCK, [n], R)
    assert res.ok and res.cut_area_per_setup == pytest.approx([area])
    res = check_part(part, BLOCK, [Z, n], R)
    assert res.ok and res.cut_area_per_setup == pytest.approx([0.0, area])


def t_slot() -> bd.Part:
    """BLOCK with a T-slot across it along y: a 7 mm neck from the top (z 5..15) over a 20 mm wide
    channel (z -5..5)."""
    return BLOCK - box(-3.5, 3.5, -31, 31, 4, 16) - box(-10, 10, -31, 31, -5, 5)


def test_t_slot_walls_fine_but_floor_unreachable():
    res = check_part(t_slot(), BLOCK, [Z], R)
    assert not res.ok
    cut = {}
    for f in res.faces:
        if f.kind != "input":
            g = bd.Solid(t_slot().wrapped).faces()[f.index].center()
            cut[(round(g.X, 1), round(g.Z, 1))] = f
    neck = [cut[(-3.5, 10.0)], cut[(3.5, 10.0)]]
    assert all(f.kind == "wall" and f.reachable for f in neck)
    floor = cut[(0.0, -5.0)]
    assert floor.kind == "floor" and not floor.reachable
    assert [cut[(-10.0, 0.0)].reachable, cut[(10.0, 0.0)].reachable] == [False, False]
    assert cut[(-6.8, 5.0)].kind == "uncuttable" and cut[(6.8, 5.0)].kind == "uncuttable"  # ceilings face -z
    assert res.unreachable_area == pytest.approx(20 * 60 + 2 * 10 * 60)


def two_pockets() -> bd.Part:
    """A part that needs two setups: the rounded top pocket, and a pocket in the +x side (x 20..30)."""
    return pocket_part(R) - box(20, 31, -10, 10, -10, 0)


def test_propose_setups_finds_the_two_needed():
    got = propose_setups(two_pockets(), BLOCK, R)
    assert len(got) == 2
    assert sorted(tuple(np.round(d, 9)) for d in got) == [(0, 0, 1), (1, 0, 0)]
    assert [tuple(np.round(d, 9)) for d in propose_setups(pocket_part(R), BLOCK, R)] == [(0, 0, 1)]
    res = check_part(two_pockets(), BLOCK, got, R)
    assert res.uncuttable_area == 0 and res.unreachable_area == 0
    # the side pocket's four edges run along x between walls of the +x setup: sharp
    assert len(res.sharp_corners) == 4


def _trsf() -> gp_Trsf:
    t = gp_Trsf()
    t.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(1, 2, 3)), math.radians(37))
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(10, -20, 5))
    return move.Multiplied(t)


def _moved(shape, trsf) -> bd.Solid:
    return bd.Solid(BRepBuilderAPI_Transform(shape.wrapped, trsf, True).Shape())


def _verdict(res) -> tuple:
    faces = sorted((f.kind, f.reachable, f.setup, round(f.area, 6)) for f in res.faces)
    return (
        res.ok,
        faces,
        len(res.sharp_corners),
        len(res.narrow_slots),
        len(res.thin_teeth),
        len(res.small_rounds),
        np.round(res.cut_area_per_setup, 6).tolist(),
    )


@pytest.mark.parametrize(
    "make, setups",
    [(t_slot, [Z]), (two_pockets, [Z, [1, 0, 0]]), (lambda: through_slot(5.0), [Z]), (lambda: tongue(4.0), [Z])],
)
def test_verdicts_do_not_depend_on_placement(make, setups):
    trsf = _trsf()
    m = np.array([[trsf.Value(i, j) for j in (1, 2, 3)] for i in (1, 2, 3)])
    part = make()
    here = check_part(part, BLOCK, setups, R)
    there = check_part(_moved(part, trsf), _moved(BLOCK, trsf), [m @ np.asarray(s, float) for s in setups], R)
    assert _verdict(here) == _verdict(there)


def test_proposed_setups_move_with_the_part():
    trsf = _trsf()
    m = np.array([[trsf.Value(i, j) for j in (1, 2, 3)] for i in (1, 2, 3)])
    here = propose_setups(two_pockets(), BLOCK, R)
    there = propose_setups(_moved(two_pockets(), trsf), _moved(BLOCK, trsf), R)
    assert sorted(np.round(m @ d, 6).tolist() for d in here) == sorted(np.round(there, 6).tolist())


def test_bad_input_raises_input_error():
    part = pocket_part()
    for radius in (0.0, -1.0, float("nan")):
        with pytest.raises(InputError, match="tool radius"):
            check_part(part, BLOCK, [Z], radius)
    with pytest.raises(InputError, match="setup"):
        check_part(part, BLOCK, [[0, 0, 0]], R)
    with pytest.raises(InputError, match="setup"):
        check_part(part, BLOCK, [], R)
    with pytest.raises(InputError, match="clearance"):
        check_part(part, BLOCK, [Z], R, -0.1)
    with pytest.raises(InputError, match="one list per part"):
        check_assembly([part, part], BLOCK, [[Z]], R)


def _planar_cut_normals(part: bd.Solid, shape: bd.Solid) -> tuple[list[np.ndarray], float]:
    """The test's own cut faces: planar faces of the part on no plane of the input's (all planar)
    faces.  Returns their distinct outward normals, largest total area first, and their area."""
    planes = []
    for f in shape.faces():
        pl = bd.Plane(f)
        planes.append((np.array(tuple(pl.z_dir)), np.array(tuple(pl.z_dir)) @ np.array(tuple(pl.origin))))
    groups: list[list] = []
    total = 0.0
    for f in part.faces():
        assert f.geom_type == bd.GeomType.PLANE
        n = np.array(tuple(f.normal_at(f.center())))
        p = np.array(tuple(f.center()))
        if any(abs(abs(n @ m) - 1) < 1e-9 and abs(m @ p - e) < 1e-6 for m, e in planes):
            continue
        total += f.area
        g = next((g for g in groups if g[0] @ n > 1 - 1e-9), None)
        if g is None:
            groups.append([n, 0.0])
            g = groups[-1]
        g[1] += f.area
    return [g[0] for g in sorted(groups, key=lambda g: -g[1])], total


def test_todays_corner_design_has_sharp_pocket_corners():
    import core
    from core.shapes import builtin_directions, builtin_shape

    result = core.design("joint_corner3", directions=builtin_directions("joint_corner3"))
    assert result.valid
    shape = builtin_shape("joint_corner3")
    setups, areas = zip(*(_planar_cut_normals(p, shape) for p in result.parts))
    report = check_assembly(result.parts, shape, list(setups), R)
    assert not report.ok
    for res, area in zip(report.parts, areas):
        # the checker's cut faces are the test's (faces on no input plane)
        assert res.cut_area == pytest.approx(area, rel=1e-9)
        assert res.uncuttable_area == 0  # every cut face is a floor or a wall of its own normal
    assert sum(len(r.sharp_corners) for r in report.parts) >= 4
    assert any(line.startswith("part ") and "sharp inside corner" in line for r in report.parts for line in r.problems)


def test_cli_reports_exit_codes_and_json(tmp_path, capsys):
    from core.cli import main

    bd.export_brep(pocket_part(), str(tmp_path / "sharp.brep"))
    bd.export_brep(pocket_part(R), str(tmp_path / "round.brep"))
    bd.export_brep(BLOCK, str(tmp_path / "block.brep"))
    block = str(tmp_path / "block.brep")
    assert main(["cnc3", str(tmp_path / "sharp.brep"), "--shape", block, "--tool-radius", "3"]) == 1
    out = capsys.readouterr().out
    assert out.startswith("cnc3: NO") and out.count("sharp inside corner") == 4
    # the proposed setup for the rounded pocket is +Z alone; given in a file it gives the same verdict
    assert main(["cnc3", str(tmp_path / "round.brep"), "--shape", block, "--tool-radius", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["ok"] and d["parts"][0]["setups"] == [[0.0, 0.0, 1.0]]
    (tmp_path / "setups.json").write_text(json.dumps({"setups": [[[0, 0, 1]]]}))
    assert (
        main(
            [
                "cnc3",
                str(tmp_path / "round.brep"),
                "--shape",
                block,
                "--tool-radius",
                "3",
                "--setups",
                str(tmp_path / "setups.json"),
            ]
        )
        == 0
    )
    capsys.readouterr()
    for bad, what in (
        (["--tool-radius", "0"], "tool radius"),
        (["--tool-radius", "3", "--setups", "nope.json"], "does not exist"),
    ):
        assert main(["cnc3", str(tmp_path / "round.brep"), "--shape", block] + bad) == 2
        err = capsys.readouterr().err
        assert what in err and len(err.strip().splitlines()) == 1


def test_empty_shapes_are_refused():
    with pytest.raises(InputError, match="part"):
        check_part("not a shape", BLOCK, [Z], R)
    with pytest.raises(InputError, match="input shape"):
        check_part(BLOCK, None, [Z], R)


def test_a_ray_grazing_an_edge_along_a_wall_is_not_blocked():
    """A step: lower floor z = 0 (x < 0), wall x = 0, upper floor z = 10 (x > 0).  The tool's axis
    running up the wall touches the upper floor only on its edge: that is not a face in the way
    (candidate 0 of joint_l was rejected for 3 such samples at a pocket floor's edge)."""
    from core.fabrication.probes import RayCaster
    from core.geometry.topology import raw_faces

    step = box(-20, 20, -10, 10, -10, 0) + box(0, 20, -10, 10, 0, 10)
    caster = RayCaster(raw_faces(step), 100.0, 1e-6)
    up = np.array(Z)
    grazing, free, inside = caster.hits(np.array([[0.0, 0.0, 1.0], [-0.5, 0.0, 1.0], [0.5, 0.0, 1.0]]), up)
    assert grazing is None and free is None
    assert inside is not None and inside[0] == pytest.approx(9.0)
    # the lower floor is reachable from +Z everywhere, also at its samples beside the wall
    res = check_part(step, box(-20, 20, -10, 10, -10, 10), [Z], R)
    lower = [f for f in res.faces if f.kind == "floor"]
    assert lower and all(f.reachable for f in lower), res.problems
