"""Joints from members (core.joints): union, default directions, labels and colours in the STEP, gallery, CLI,
bad input.  The directions are checked against a brute-force test that shares nothing with the design rule
(no bounding boxes, no centroids): slide the member along +d and -d and see which way it comes free."""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest

import core
from core.cli import main
from core.errors import InputError
from core.io.parts import load_parts
from core.joints import Member, MemberError, check_tool_fits, joint_from_members
from core.joints.gallery import GALLERY
from core.shapes import builtin_directions, builtin_shape


def _box(x0, y0, z0, x1, y1, z1) -> bd.Solid:
    return bd.Solid.make_box(x1 - x0, y1 - y0, z1 - z0).moved(bd.Location((x0, y0, z0)))


def _l_members():
    """An L of two 60 x 60 beams, 250 long, lapped over the corner square (hand-made, not the gallery's)."""
    return [Member(_box(0, 0, 0, 250, 60, 60), "rail", (0.8, 0.3, 0.1)), Member(_box(0, 0, 0, 60, 250, 60), "leg")]


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def _engagement(member: bd.Solid, others: list[bd.Solid], d: np.ndarray, reach: float, steps: int = 10) -> int:
    """How long the member stays engaged when slid along d: over slides s = reach/steps .. reach (mm), the
    count of (slide, other member) with the moved member still touching or overlapping that other."""
    count = 0
    for s in np.linspace(reach / steps, reach, steps):
        moved = member.moved(bd.Location(tuple(float(c) for c in s * d)))
        count += sum(moved.distance_to(o) <= 1e-6 for o in others)
    return count


def _check_points_away(members: list[Member], directions: np.ndarray) -> None:
    """Each moving member comes free sooner along its direction than against it."""
    for k, (m, d) in enumerate(zip(members, directions)):
        if not np.linalg.norm(d) > 0:
            continue
        others = [o.solid for j, o in enumerate(members) if j != k]
        reach = m.solid.bounding_box().diagonal
        ahead, back = _engagement(m.solid, others, d, reach), _engagement(m.solid, others, -d, reach)
        assert ahead < back, (m.label, d, ahead, back)


def test_l_union_and_directions_away_from_the_corner():
    members = _l_members()
    joint = joint_from_members(members)
    assert joint.shape.is_valid and len(joint.shape.solids()) == 1
    # hand-computed: two 250 x 60 x 60 beams sharing the 60^3 corner cube
    assert joint.shape.volume == pytest.approx(2 * 250 * 60 * 60 - 60**3, rel=1e-9)
    np.testing.assert_allclose(joint.directions, [[1, 0, 0], [0, 1, 0]], atol=1e-9)
    assert joint.labels == ["rail", "leg"] and joint.colors == [(0.8, 0.3, 0.1), None]
    np.testing.assert_allclose(joint.node, [30, 30, 30], atol=0.1)  # within the 0.05 mm contact pad
    _check_points_away(members, joint.directions)
    swapped = joint_from_members(members[::-1])
    np.testing.assert_allclose(swapped.directions, joint.directions[::-1], atol=1e-9)


def test_build123d_parts_are_members():
    """A build123d scripter's `Box(...)` or boolean result is a Part (a Compound of one solid), not a Solid:
    it is a member with its label and colour; a Part of two solids is refused naming the member."""
    rail = bd.Pos(125, 30, 30) * bd.Box(250, 60, 60)
    rail.label, rail.color = "rail", bd.Color(0.8, 0.3, 0.1)
    leg = bd.Pos(30, 125, 30) * bd.Box(60, 250, 60) - bd.Pos(30, 200, 30) * bd.Cylinder(5, 60)
    assert not isinstance(rail, bd.Solid) and not isinstance(leg, bd.Solid)
    joint = joint_from_members([rail, leg])
    assert joint.labels == ["rail", "member 2"] and joint.colors[1] is None
    np.testing.assert_allclose(joint.colors[0], (0.8, 0.3, 0.1), atol=1e-6)
    # hand-computed: the two beams less their shared 60^3 cube and the 5 mm hole through the leg
    assert joint.shape.volume == pytest.approx(2 * 250 * 60 * 60 - 60**3 - np.pi * 25 * 60, rel=1e-6)
    np.testing.assert_allclose(joint.directions, [[1, 0, 0], [0, 1, 0]], atol=1e-9)
    two = bd.Box(10, 10, 10) + bd.Pos(100, 0, 0) * bd.Box(10, 10, 10)
    with pytest.raises(MemberError, match="member 2 .* holds 2 solids"):
        joint_from_members([rail, two])


def test_butt_joint_and_override_and_held():
    # the leg butts against the rail's side (touching, not overlapping); default: leg leaves along +y
    members = [Member(_box(0, 0, 0, 250, 60, 60), "rail"), Member(_box(0, 60, 0, 60, 300, 60), "leg")]
    joint = joint_from_members(members)
    np.testing.assert_allclose(joint.directions[1], [0, 1, 0], atol=1e-9)
    _check_points_away(members, joint.directions)
    given = joint_from_members(members, directions=[None, (0, 0, 5)])
    np.testing.assert_allclose(given.directions[1], [0, 0, 1])
    assert given.why[1] == "given"
    held = joint_from_members(members, directions=[(0, 0, 0), None])
    assert held.to_dict()["held"] == [True, False] and not np.any(held.directions[0])


@pytest.mark.parametrize("name", ["joint_t", "joint_post120", "joint_cabinet"])  # joint_corner: as the L
def test_gallery_defaults_point_away(name):
    members = GALLERY[name]()
    joint = joint_from_members(members)
    d = joint.directions
    assert len({tuple(np.round(v, 6)) for v in d}) == len(d)  # distinct: the pipeline refuses repeats
    _check_points_away(members, d)


def test_space_node_follows_the_struts():
    joint = joint_from_members(GALLERY["joint_node4"]())  # struts built along the tetrahedral directions
    expected = np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]) / np.sqrt(3)
    np.testing.assert_allclose(joint.directions, expected, atol=1e-6)
    np.testing.assert_allclose(joint.node, 0.0, atol=0.1)


def test_labels_and_colours_reach_the_step(tmp_path):
    result = core.design(_l_members())
    assert result.valid and result.labels == ["rail", "leg"]
    assert result.record["members"]["labels"] == ["rail", "leg"]
    result.export(tmp_path / "out")
    step = tmp_path / "out" / "assembly.step"
    assert [p.label for p in load_parts([str(step)])] == ["rail", "leg"]
    colours = [tuple(c.color)[:3] for c in bd.import_step(str(step)).children]
    np.testing.assert_allclose(colours[0], (0.8, 0.3, 0.1), atol=1e-3)
    np.testing.assert_allclose(colours[1], (0.25, 0.55, 0.90), atol=1e-3)  # no colour: the palette's second
    # the parts tile the union
    assert sum(p.volume for p in result.parts) == pytest.approx(result.shape.volume, rel=1e-6)


# joint_l runs through the CLI test, joint_splice and joint_post2 are designed in full below
@pytest.mark.parametrize("name", ["joint_t", "joint_corner", "joint_node4", "joint_post120"])
def test_gallery_kinematic_stage(name):
    result = core.design(GALLERY[name](), stage="kinematic")
    assert result.valid, result.reason
    assert builtin_directions(name) == [tuple(v) for v in np.asarray(result.directions).tolist()]


def test_api_takes_a_gallery_joint_by_name():
    """core.design("joint_t") is the joint of its members, as `coordasm design joint_t` is (it asked for
    directions); given a preset or part count, the name is still the union as a plain built-in shape."""
    result = core.design("joint_t", stage="kinematic")
    assert result.valid, result.reason
    assert result.record["members"]["labels"] == [m.label for m in GALLERY["joint_t"]()]
    assert builtin_directions("joint_t") == [tuple(v) for v in np.asarray(result.directions).tolist()]
    assert "members" not in core.design("joint_t", parts=2, stage="kinematic").record


def test_cabinet_kinematic_stage_takes_the_member_axes():
    """A board joint is designed in one step: at stage kinematic the cone route designs the cabinet, with the
    member axes (the cone route's defaults), not the boards' outer normals (the board joint's defaults)."""
    result = core.design(GALLERY["joint_cabinet"](), stage="kinematic")
    assert result.valid, result.reason
    assert "designed in one step" in result.record["members"]["board_joint"]
    axes = joint_from_members(GALLERY["joint_cabinet"](), board_joint=False).directions
    np.testing.assert_allclose(result.directions, axes, atol=1e-12)
    assert not np.allclose(np.abs(axes), np.abs(joint_from_members(GALLERY["joint_cabinet"]()).directions))


def test_gallery_full_design_splice_and_held_post():
    result = core.design(GALLERY["joint_splice"]())
    assert result.valid, result.reason
    assert result.labels == [m.label for m in GALLERY["joint_splice"]()]
    assert result.report.unique_coordinate_motion
    # the held corner post: its beams are housed in it (core.joints.held_node), also in the default process
    result = core.design(GALLERY["joint_post2"]())
    assert result.valid and result.report.unique_coordinate_motion
    assert result.record["thin_material"]["ok"]
    assert result.labels == [m.label for m in GALLERY["joint_post2"]()]


def test_builtin_union_name():
    assert builtin_shape("joint_t").volume == pytest.approx(400 * 60 * 60 + 240 * 60 * 60, rel=1e-9)


def _write_member(path, solid, label=None, rgb=None):
    if label is not None:
        solid.label = label
    if rgb is not None:
        solid.color = bd.Color(*rgb)
    bd.export_step(bd.Compound(children=[solid]) if label else solid, str(path))
    return str(path)


def test_a_step_read_by_build123d_keeps_its_colour(tmp_path):
    """bd.import_step gives a Compound whose solid's leaf carries the file's colour (the Compound has none):
    the member keeps it, as the CLI's member files do."""
    path = _write_member(tmp_path / "rail.step", bd.Box(250, 60, 60), "Rail", (0.8, 0.2, 0.2))
    read = bd.import_step(path)
    assert read.color is None  # what made the member fall back to the palette
    joint = joint_from_members([read, bd.Pos(95, 95, 0) * bd.Box(60, 250, 60)])
    assert joint.labels[0] == "Rail"
    assert joint.colors[0] == pytest.approx((0.8, 0.2, 0.2), abs=1e-6)


def test_cli_members_from_files(tmp_path, capsys):
    a = _write_member(tmp_path / "a.step", _box(0, 0, 0, 250, 60, 60), "rail", (0.8, 0.3, 0.1))
    b = _write_member(tmp_path / "leg.step", _box(0, 0, 0, 60, 250, 60))
    from core.joints.design import members_of

    read = members_of([a, b])
    np.testing.assert_allclose(read[0].color, (0.8, 0.3, 0.1), atol=1e-3)  # the file's colour
    assert [m.label for m in read] == ["rail", "leg"]
    rc, out, err = _run(capsys, "design", a, b, "--out", str(tmp_path / "out"), "--stage", "kinematic")
    assert rc == 0, err
    record = json.loads((tmp_path / "out" / "design.json").read_text())
    assert record["members"]["labels"] == ["rail", "leg"]  # the solid's name, else the file stem
    np.testing.assert_allclose(record["directions"], [[1, 0, 0], [0, 1, 0]], atol=1e-9)
    d = tmp_path / "d.json"
    d.write_text(json.dumps({"directions": [[1, 0, 0], [0, 0, 1]]}))
    rc, out, err = _run(
        capsys, "design", a, b, "--directions", str(d), "--out", str(tmp_path / "o2"), "--stage", "kinematic"
    )
    assert rc == 0, err
    record2 = json.loads((tmp_path / "o2" / "design.json").read_text())
    assert record2["members"]["why"] == ["given", "given"]
    assert record["inputs"]["directions_source"] == {"kind": "members"}  # the member axes, not "explicit"
    assert record2["inputs"]["directions_source"] == {"kind": "explicit"}  # --directions
    rc, out, err = _run(capsys, "design", "joint_l", "--out", str(tmp_path / "o3"), "--stage", "kinematic")
    assert rc == 0, err
    assert json.loads((tmp_path / "o3" / "design.json").read_text())["members"]["labels"] == ["rail x", "rail y"]


def _bad(capsys, tmp_path, *argv, match):
    rc, out, err = _run(capsys, "design", *argv, "--out", str(tmp_path / "bad"))
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], err
    assert not (tmp_path / "bad").exists()


def test_cli_bad_members(tmp_path, capsys):
    a = _write_member(tmp_path / "a.step", _box(0, 0, 0, 250, 60, 60))
    far = _write_member(tmp_path / "far.step", _box(400, 0, 0, 460, 60, 60))
    b = _write_member(tmp_path / "b.step", _box(0, 0, 0, 60, 250, 60))
    _bad(capsys, tmp_path, *[a] * 7, match="7 members given")
    _bad(capsys, tmp_path, a, b, far, match="member 3 (far) does not touch the others")
    _bad(capsys, tmp_path, a, b, "--preset", "tetra4", match="do not apply to members")
    _bad(capsys, tmp_path, "joint_l", a, match="joint_l is a built-in shape, not a member file; give it alone")
    d = tmp_path / "d.json"
    d.write_text(json.dumps({"directions": [[1, 0, 0]]}))
    _bad(capsys, tmp_path, a, b, "--directions", str(d), match="1 directions for 2 members")


def test_api_bad_members():
    beam = _box(0, 0, 0, 250, 60, 60)
    with pytest.raises(MemberError, match="1 member"):
        joint_from_members([Member(beam, "a")])
    with pytest.raises(MemberError, match="7 member"):
        joint_from_members([Member(beam, f"m{k}") for k in range(7)])
    with pytest.raises(MemberError, match="member 2 is a Face"):
        joint_from_members([beam, bd.Face.make_rect(10, 10)])
    open_box = bd.Solid(bd.Shell(beam.faces()[:5]).wrapped)
    with pytest.raises(MemberError, match="member 2 .* not a valid closed solid"):
        joint_from_members([beam, open_box])
    with pytest.raises(MemberError, match="only touch along an edge"):  # an edge contact joins nothing
        joint_from_members([beam, _box(250, 60, 0, 500, 120, 60)])
    assert issubclass(MemberError, InputError)


def test_member_given_twice_or_inside_another_is_refused():
    """A member with no material outside the others (the same file given twice, a block inside a beam) would
    get a part carved from the others' material: refused naming it.  A ball (degenerate pole edges, which
    build123d's is_manifold counts as holes) is a valid closed member."""
    rail, leg = _box(0, 0, 0, 250, 60, 60), _box(0, 0, 0, 60, 250, 60)
    with pytest.raises(MemberError, match=r"member 1 \(member 1\) lies wholly inside the others \(given twice\?\)"):
        joint_from_members([rail, rail, leg])
    with pytest.raises(MemberError, match="member 3 .* lies wholly inside"):
        joint_from_members([rail, leg, _box(100, 10, 10, 200, 50, 50)])
    ball = bd.Solid.make_sphere(25).moved(bd.Location((250, 30, 30)))  # half of it inside the rail's end
    joint = joint_from_members([rail, ball])
    assert joint.shape.volume == pytest.approx(250 * 3600 + 2 / 3 * np.pi * 25**3, rel=1e-6)


def test_directions_source_says_which_directions_the_caller_gave(tmp_path, capsys):
    """inputs.directions_source (design.json, --json): "members" for the member defaults, "explicit" only
    where every direction was given; a held member is one the caller set."""
    members = _l_members()
    assert joint_from_members(members).directions_source() == {"kind": "members"}
    assert joint_from_members(members, [None, (0, 0, 1)]).directions_source() == {"kind": "members", "given": [2]}
    assert joint_from_members(members, [(0, 0, 0), None]).directions_source() == {"kind": "members", "given": [1]}
    assert joint_from_members(members, [(1, 0, 0), (0, 0, 1)]).directions_source() == {"kind": "explicit"}
    rc, out, err = _run(capsys, "design", "joint_l", "--stage", "kinematic", "--json", "--out", str(tmp_path / "l"))
    assert rc == 0, err
    summary = json.loads(out)
    assert summary["directions_source"] == {"kind": "members"}
    assert summary["members"]["why"][0].startswith("long axis")
    mixed = core.design(members, directions=[None, (0, 0, 1)], stage="kinematic")
    assert mixed.record["inputs"]["directions_source"] == {"kind": "members", "given": [2]}


def test_kept_default_rows_go_as_defaults(monkeypatch):
    """The workbench's table holds every row, defaults included (6 digits): rows equal to the member's
    default go as None, an edited row stays; a kept row whose default an edited row would move stays too."""
    from core.joints.members import kept_defaults as kept_and_joint

    def kept_defaults(items, rows):
        return kept_and_joint(items, rows)[0]

    members = _l_members()
    assert kept_defaults(members, [[1, 0, 0], [0, 1.000001, 0]]) == [None, None]
    assert kept_defaults(members, [[1, 0, 0], [0, 0, 2]]) == [None, [0, 0, 2]]
    assert kept_defaults(members, [[0, 0, 0], [0, 1, 0]]) == [[0, 0, 0], None]
    # the rail's default +x taken by the leg: the rail, kept, would get another side, so both rows stay
    assert kept_defaults(members, [[1, 0, 0], [1, 0, 0]]) == [[1, 0, 0], [1, 0, 0]]
    # a carcass corner's defaults are the boards' normals, which the cone route replaces by the member axes
    # where the board joint cannot be built: the rows go as given, so the design moves what the rows show
    boards = GALLERY["joint_cabinet"]()
    normals = joint_from_members(boards).directions.tolist()
    assert kept_defaults(boards, normals) == normals
    # members without defaults (assign_directions found no free side for one): the rows go as given
    import core.joints.members as jm

    real = jm.joint_from_members

    def no_defaults(items, directions=None, **kw):
        if directions is None:
            raise MemberError("member 2 (leg): every side of it points where another member already moves")
        return real(items, directions, **kw)

    monkeypatch.setattr(jm, "joint_from_members", no_defaults)
    assert kept_defaults(members, [[1, 0, 0], [0, 1, 0]]) == [[1, 0, 0], [0, 1, 0]]


def test_the_workbench_fuses_its_members_once_per_recompute(monkeypatch):
    """kept_defaults hands design_members the Joint it built for the kept rows: the members are fused once
    (all rows at their defaults) or twice (an edited row), not once more in design_members, and the design
    is the one design_members builds for those rows itself."""
    import core.joints.design as jd
    import core.joints.members as jm

    real, fused = jm.joint_from_members, []

    def counted(items, directions=None, **kw):
        fused.append(directions)
        return real(items, directions, **kw)

    monkeypatch.setattr(jm, "joint_from_members", counted)
    monkeypatch.setattr(jd, "joint_from_members", counted)
    for rows, builds in (([[1, 0, 0], [0, 1, 0]], 1), ([[1, 0, 0], [0, 0, 2]], 2)):
        fused.clear()
        kept, joint = jm.kept_defaults(_l_members(), rows)
        reused = jd.design_members(_l_members(), kept, joint=joint, stage="kinematic")
        assert len(fused) == builds
        fresh = jd.design_members(_l_members(), kept, stage="kinematic")
        assert len(fused) == builds + 1
        assert reused.record["members"] == fresh.record["members"]
        untimed = [
            {**r.record["inputs"], "shape_info": {**r.record["inputs"]["shape_info"], "load_time": 0}}
            for r in (reused, fresh)
        ]
        assert untimed[0] == untimed[1]
        assert np.array_equal(reused.directions, fresh.directions)


def test_given_directions_are_judged_by_ratio_not_by_overflowing_norms():
    """[1e300, 0, 0] has an infinite float norm and [0, 1e-300, 0] a zero one: both are directions (as
    core.design judges them), not a held member and not "every direction is zero"."""
    joint = joint_from_members(_l_members(), [[1e300, 0, 0], [0, 1e-300, 0]])
    np.testing.assert_allclose(joint.directions, [[1, 0, 0], [0, 1, 0]], atol=1e-12)
    assert joint.why == ["given", "given"]


def test_brep_members_take_the_units_and_step_members_their_own(tmp_path, capsys):
    """--units says what a BREP member's unit is (BREP files carry none); a STEP member keeps its own."""
    bd.export_brep(_box(0, 0, 0, 25, 6, 6), str(tmp_path / "rail.brep"))  # cm
    bd.export_brep(_box(0, 0, 0, 6, 25, 6), str(tmp_path / "leg.brep"))
    step = _write_member(tmp_path / "post.step", _box(0, 0, 60, 60, 60, 310))  # mm, on top of the corner
    brep = [str(tmp_path / "rail.brep"), str(tmp_path / "leg.brep")]
    rc, out, err = _run(
        capsys, "design", *brep, step, "--units", "cm", "--stage", "kinematic", "--out", str(tmp_path / "o")
    )
    assert rc == 0, err
    record = json.loads((tmp_path / "o" / "design.json").read_text())
    assert record["members"]["sections_mm"] == pytest.approx([60.0, 60.0, 60.0])
    assert record["members"]["labels"] == ["rail", "leg", "post"]
    np.testing.assert_allclose(record["inputs"]["shape_info"]["bbox_max"], [250, 250, 310], atol=1e-6)


def test_tool_must_fit_the_sections():
    boards = GALLERY["joint_cabinet"]()  # 18 mm boards
    joint = joint_from_members(boards)
    check_tool_fits(joint, 8.9)  # 2R = 17.8 < 18
    with pytest.raises(MemberError) as err:
        check_tool_fits(joint, 9.0)
    assert "member 1 (side)" in str(err.value) and "18 mm" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(MemberError, match="positive"):
        check_tool_fits(joint, 0.0)
    with pytest.raises(MemberError, match="too large for member 1"):  # checked before any design work
        core.design(boards, tool_radius=12.0)
