"""Issue 10 items 3-4: a carcass corner of three 18 mm boards (160 x 150) designed end to end through the CLI in
cnc3 (R 3, C 0.2) by the board joint (core.joints.board_joint), judged on the exported B-rep by code that
does not share the design's assumptions: bounding boxes, OCCT distances, core.verify, the cnc3 checker,
and the per-axis rescaling that box fingers alone cannot stop."""

from __future__ import annotations

import contextlib
import io
import json

import build123d as bd
import numpy as np
import pytest

import core
from core.cli import main
from core.fabrication.cnc3 import check_assembly
from core.io.parts import load_parts
from core.joints.board_joint import BoardJointError, board_route, lock_size
from core.joints.gallery import _box
from core.joints.members import Member, joint_from_members

R, C, T = 3.0, 0.2, 18.0
DEEP, HIGH, WIDE = 150.0, 160.0, 160.0  # three fingers and the lock per edge; at 100 x 120 the lock's and the
# fingers' thin strips (fixed sizes) took 2.4 % of each part's area (the rule allows 2), the gallery's 1.4 %
OUTER = np.array([[-1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])  # side out, top up, back out the back


def _boards() -> list[Member]:
    """A small carcass corner: an 18 mm side (DEEP, HIGH), a top on it (WIDE x DEEP), a back over both."""
    return [
        Member(_box(0, 0, 0, T, DEEP, HIGH), "side"),
        Member(_box(0, 0, HIGH, WIDE, DEEP, HIGH + T), "top"),
        Member(_box(0, DEEP, 0, WIDE, DEEP + T, HIGH + T), "back"),
    ]


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """The CLI run on three STEP files: (design.json, the final solids in part order, the members)."""
    tmp = tmp_path_factory.mktemp("cabinet")
    members = _boards()
    files = []
    for m in members:
        m.solid.label = m.label
        bd.export_step(bd.Compound(children=[m.solid]), str(tmp / f"{m.label}.step"))
        files.append(str(tmp / f"{m.label}.step"))
    out, err = io.StringIO(), io.StringIO()
    argv = ["design", *files, "--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2"]
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv + ["--out", str(tmp / "out"), "--json"])
    assert rc == 0, err.getvalue()
    record = json.loads((tmp / "out" / "design.json").read_text())
    by_label = {p.label: p.solid for p in load_parts([str(tmp / "out" / "assembly.step")])}
    return record, [bd.Solid(by_label[m.label].wrapped) for m in members], members


def test_the_summary_line_places_every_reported_dogbone(designed):
    """Each part's summary line counts its dogbones per mate, and every reported corner lies in the span it
    gives (its fixed coordinates within 0.05 mm, the varying one between the printed ends)."""
    import re

    from core.process.dogbone_line import dogbone_line

    record, _, _ = designed
    for p in record["parts"]:
        bones, k = p["machining"]["dogbones"], p["machining"]["part"]
        line = dogbone_line(k, bones)
        assert line.startswith(f"dogbones {len(bones)}: ")
        groups = re.findall(r"(\d+) at the edge with part (\d+) \(([^)]*)\)", line)
        assert sum(int(n) for n, _, _ in groups) == len(bones) and len(groups) == 2  # a corner: two mates
        for n, mate, where in groups:
            mine = [b["corner_mm"] for b in bones if int(mate) in b["edge"] and k in b["edge"]]
            assert len(mine) == int(n)
            for axis, lo, hi in re.findall(r"([xyz]) (-?[\d.]+)(?: \.\. (-?[\d.]+))?", where):
                c = [b["xyz".index(axis)] for b in mine]
                if hi:
                    assert float(lo) - 0.05 <= min(c) and max(c) <= float(hi) + 0.05
                else:
                    assert max(abs(v - float(lo)) for v in c) <= 0.05


def test_the_board_joint_designs_the_corner(designed):
    record, solids, _ = designed
    assert record["valid"], record["reason"]
    kin = record["kinematic"]
    assert kin["partition"] == "board joint" and kin["translation_dof"] == 1
    np.testing.assert_allclose(record["directions"], OUTER, atol=1e-12)
    steps = [t for t in kin["teeth"] if t["kind"] == "lock step"]  # two per edge, one of each board
    assert sorted(tuple(t["edge"]) for t in steps) == [(1, 2), (1, 2), (1, 3), (1, 3), (2, 3), (2, 3)]
    assert all({t["owner"] for t in steps if t["edge"] == s["edge"]} == set(s["edge"]) for s in steps)
    assert all(t["width_mm"] >= 4 * R and t["depth_mm"] >= 2 * R + 2 * C for t in steps)
    assert all(f["width_mm"] >= 2 * R + C and f["depth_mm"] == T for f in kin["teeth"] if f["kind"] == "finger")
    for part in record["parts"]:  # fingers from the inner face, one setup per mitre: 3
        assert len(part["machining"]["setups"]) == 3
    assert sum(len(p["machining"]["dogbones"]) for p in record["parts"]) == kin["dogbones"] > 0
    assert record["thin_material"]["ok"] and record["finite_motion"]["ok"] and record["tiling_nominal"]["ok"]


def test_parts_are_the_boards(designed):
    _, solids, members = designed
    union = members[0].solid.fuse(members[1].solid, members[2].solid)
    for s, m in zip(solids, members):
        assert s.is_valid and len(s.solids()) == 1
        a, b = s.bounding_box(), m.solid.bounding_box()
        for c in "XYZ":  # within the board's box grown by a finger's reach (one board thickness)
            assert getattr(a.min, c) >= getattr(b.min, c) - T - 1e-6
            assert getattr(a.max, c) <= getattr(b.max, c) + T + 1e-6
        # what a board gains or loses is in its corner prisms: at most T^2 per mm of its two edges
        edges = sum(sorted(2 * np.array(tuple(b.size)))[1:]) / 2
        assert abs(s.volume - m.solid.volume) <= T * T * edges
    # no overlaps, at least the clearance apart (OCCT's distance), and together less than the union by gaps only
    for i in range(3):
        for j in range(i + 1, 3):
            assert solids[i].distance_to(solids[j]) >= C * (1 - 1e-6)
    total = sum(s.volume for s in solids)
    assert union.volume - 0.02 * union.volume < total < union.volume


def test_unique_motion_on_the_final_brep(designed):
    _, solids, _ = designed
    rep = core.verify(solids, directions=OUTER, gap=C, curved=False)
    assert rep.unique_coordinate_motion and rep.to_dict()["matches_directions"] is True, rep.reason
    assert not core.verify(solids, directions=OUTER, gap=0.0, curved=False).unique  # the gaps are real


def test_cnc3_checker_passes(designed):
    record, solids, members = designed
    union = members[0].solid.fuse(members[1].solid, members[2].solid).clean()
    setups = [p["machining"]["setups"] for p in record["parts"]]
    report = check_assembly(solids, union, setups, R, clearance=C)
    assert report.ok, report.to_dict()


def test_contacts_lie_on_board_faces_but_for_the_locks(designed):
    """Every contact plane is parallel to a board face, except the lock mitres' (normals at 45 degrees
    between two boards' normals).  Those are needed: the motion with each axis rescaled (x1, y2, z3)
    opens or slides every axis-parallel contact, so box fingers alone would let the boards go that way; a
    tongue's wall blocks it."""
    _, solids, _ = designed
    rep = core.verify(solids, directions=OUTER, gap=C, curved=False)
    det = rep.detection.contacts
    n = det.normals
    axis = np.isclose(np.abs(n).max(axis=1), 1.0, atol=1e-9)
    inclined = ~axis
    assert inclined.any()
    two = np.sort(np.abs(n[inclined]), axis=1)  # (0, 1/sqrt2, 1/sqrt2): between two board normals
    np.testing.assert_allclose(two, np.tile([0, 2**-0.5, 2**-0.5], (len(two), 1)), atol=1e-9)
    scaled = OUTER * np.array([1.0, 2.0, 3.0])
    opening = np.einsum("ij,ij->i", scaled[det.part_i] - scaled[det.part_j], n)  # >= 0: no penetration
    assert np.all(opening[axis] >= -1e-9)
    assert opening[inclined].min() < -1e-3


def test_boards_that_do_not_form_a_corner_fall_back_with_one_line():
    side, top, back = _boards()
    overhang = Member(_box(-20, 0, HIGH, WIDE, DEEP, HIGH + T), "top")  # the top overhangs the side
    joint = joint_from_members([side, overhang])
    boards, why = board_route(joint, {})
    assert boards is None and "past the outer face of board 1 (side)" in why and "\n" not in why
    result = core.design([side, overhang], stage="kinematic")  # the cone route designs it, with the reason
    assert result.record["members"]["board_joint"] == why
    given = joint_from_members([side, top, back], directions=[None, (1, 0, 0), None])
    boards, why = board_route(given, {})
    assert boards is None and "member 2 (top) was given direction" in why
    beam = Member(_box(0, 0, 0, 60, 60, 300), "leg")  # not all boards: not this construction, no reason
    assert board_route(joint_from_members([side, beam]), {}) == (None, None)
    with pytest.raises(BoardJointError, match="at least .* mm thick"):
        lock_size(12.0, 6.4)


def test_default_directions_of_a_carcass_corner_are_the_outer_normals():
    """What the API, CLI and the workbench's create panel show (joint_from_members) is what the board joint
    designs: each board's outer face normal, away from the others; a beam joint keeps its member axes."""
    joint = joint_from_members(_boards())
    np.testing.assert_allclose(joint.directions, OUTER, atol=1e-12)
    assert all(w.startswith("board: its outer face normal") for w in joint.why)
    given = joint_from_members(_boards(), directions=[None, (1, 0, 0), None])  # no board joint: member axes
    assert given.why[0] != joint.why[0] and given.why[1] == "given"
    rail, leg = Member(_box(0, 0, 0, 250, 60, 60), "rail"), Member(_box(0, 0, 0, 60, 250, 60), "leg")
    np.testing.assert_allclose(joint_from_members([rail, leg]).directions, [[1, 0, 0], [0, 1, 0]], atol=1e-12)


def _tool_side_widths(solid, setups, union_mesh, samples: int = 20000) -> np.ndarray:
    """The material width behind every cut face the tool's side makes (a wall or round of one of the part's
    setups: its normal perpendicular to the setup's axis), measured with trimesh alone: area-weighted
    samples on the part's triangles off the input's surface, a ray from each along its triangle's inward
    normal, the width the distance to where it leaves the part.  A tooth (finger, tongue) narrower than 2R
    shows as a short ray across it."""
    import trimesh

    verts, tris = solid.tessellate(2e-4 * solid.bounding_box().diagonal, 0.05)
    mesh = trimesh.Trimesh([tuple(v) for v in verts], tris)
    mesh.fix_normals()
    points, face = trimesh.sample.sample_surface(mesh, samples, seed=2)
    n = mesh.face_normals[face]
    axes = np.array(setups, dtype=float)
    side = (np.abs(n @ axes.T) < 1e-6).any(axis=1)
    _, off, _ = trimesh.proximity.closest_point(union_mesh, points)
    keep = side & (off > 1e-3)
    start = points[keep] - 1e-4 * n[keep]
    hit, ray, where = mesh.ray.intersects_id(start, -n[keep], multiple_hits=False, return_locations=True)
    width = np.full(int(keep.sum()), np.inf)
    width[ray] = np.linalg.norm(where - start[ray], axis=1)
    return width


def test_no_finger_or_tongue_is_narrower_than_2r(designed):
    """Issue 10: every tooth at least 2R wide in cnc3.  Across every wall and round the tool's side cuts
    (fingers, the lock's tongues, their pockets and dogbones), the material is at least 2R wide."""
    import trimesh

    record, solids, members = designed
    union = members[0].solid.fuse(members[1].solid, members[2].solid).clean()
    uv, ut = union.tessellate(1e-3)
    union_mesh = trimesh.Trimesh([tuple(v) for v in uv], ut)
    for k, (solid, part) in enumerate(zip(solids, record["parts"])):
        width = _tool_side_widths(solid, part["machining"]["setups"], union_mesh)
        assert len(width) > 100 and np.isfinite(width).all(), k  # every ray leaves the part
        assert width.min() >= 2 * R - 0.02, (k, float(width.min()))


def _mesh(solid):
    import trimesh

    verts, tris = solid.tessellate(2e-4 * solid.bounding_box().diagonal, 0.05)
    return trimesh.Trimesh([tuple(v) for v in verts], tris)


def _sliding_wall_spans(solids, directions, gap: float, per_mm2: float = 0.05) -> list[tuple]:
    """(part, mate, span along the motion, span across it) at points sampled on every planar face of every
    part that slides on another part's face (its normal perpendicular to their relative motion, the mate's
    face a gap away along it), measured with trimesh rays alone: from the middle of the gap beside the
    point, a ray each way along the face in the sliding direction and across it, to the first part it
    meets; a span is the two distances added, the contact's extent there (inf where a ray gets out)."""
    import trimesh

    meshes = [_mesh(s) for s in solids]
    everything = trimesh.util.concatenate(meshes)
    d = np.asarray(directions, dtype=float)
    out = []
    for a, solid in enumerate(solids):
        for face in solid.faces():
            if face.geom_type != bd.GeomType.PLANE:
                continue
            n = np.array(tuple(face.normal_at(face.center())))
            fv, ft = face.tessellate(1e-3)
            fm = trimesh.Trimesh([tuple(v) for v in fv], ft)
            points, _ = trimesh.sample.sample_surface(fm, max(8, int(per_mm2 * fm.area)), seed=3)
            for b in range(len(solids)):
                t = d[a] - d[b]
                if b == a or abs(float(n @ t)) > 1e-6 * np.linalg.norm(t):
                    continue
                start = points + 1e-4 * n
                loc, ray, _ = meshes[b].ray.intersects_location(
                    start, np.tile(n, (len(points), 1)), multiple_hits=False
                )
                near = np.zeros(len(points), bool)
                near[ray[np.linalg.norm(np.reshape(loc, (-1, 3)) - start[ray], axis=1) < 1.5 * gap]] = True
                if not near.any():
                    continue
                mid = points[near] + 0.5 * gap * n
                along = t / np.linalg.norm(t)
                spans = []
                for u in (along, np.cross(n, along)):
                    total = np.zeros(len(mid))
                    for sign in (1.0, -1.0):
                        dirs = np.tile(sign * u, (len(mid), 1))
                        loc, ray, _ = everything.ray.intersects_location(mid, dirs, multiple_hits=False)
                        dist = np.full(len(mid), np.inf)
                        dist[ray] = np.linalg.norm(np.reshape(loc, (-1, 3)) - mid[ray], axis=1)
                        total += dist
                    spans.append(total)
                out += [(a, b, float(x), float(y)) for x, y in zip(*spans)]
    return out


def test_every_sliding_contact_is_at_least_2r_along_and_across(designed):
    """Issue 10: no tooth narrower than 2R in cnc3, on its sliding walls too: every contact a tooth slides
    on (the lock's tongue walls and ends, the fingers' ends) reaches at least 2R in the sliding direction
    (the tongue stands 2R + 2C off the mitre) and across it, measured in the gap by rays
    (_sliding_wall_spans), not by the design's contact regions.  The narrowest contact region the design
    reports is at least 2R as well."""
    record, solids, _ = designed
    spans = _sliding_wall_spans(solids, OUTER, C)
    along = np.array([s[2] for s in spans])
    across = np.array([s[3] for s in spans])
    pairs = {(a, b) for a, b, _, _ in spans}
    assert {(0, 1), (0, 2), (1, 2)} <= {tuple(sorted(p)) for p in pairs}  # every pair slides somewhere
    assert len(spans) > 100 and min(along.min(), across.min()) >= 2 * R, (along.min(), across.min())
    # the tongues' walls are the shortest in the sliding direction: their height off the mitre, plus C
    assert along.min() < 2 * R + 3 * C + 0.05, along.min()
    assert record["holding"]["min_section_width"] >= 2 * R, record["holding"]["min_section_width"]


def test_every_round_with_a_square_mate_is_a_reported_dogbone(designed):
    """Issue 10: where the mate cannot be rounded the corner gets a dogbone and the report says which.  The
    independent corner survey on the exported parts: every concave round along a tool axis has a rounded
    mate (the tongues' pockets) or is a dogbone whose square mate fits it with the clearance; none is left with
    a mate that does not fit, none is sharp; and its dogbones are the reported ones, one round each, every
    reported corner on its round's circle (the bore's axis R from the slot's corner)."""
    from core.fabrication.corner_mates import survey_corners

    record, solids, members = designed
    union = members[0].solid.fuse(members[1].solid, members[2].solid).clean()
    setups = [p["machining"]["setups"] for p in record["parts"]]
    s = survey_corners(solids, union, setups, R, C)
    assert s.unmated == [] and s.sharp == [] and s.mated == 2 * 6  # the six tongues' pockets: 2 rounds each
    assert len(s.dogbones) == sum(len(p["machining"]["dogbones"]) for p in record["parts"]) > 0
    for k, part in enumerate(record["parts"]):
        reported = part["machining"]["dogbones"]
        found = [d for d in s.dogbones if d["part"] == k + 1]
        assert len(found) == len(reported)
        if not reported:
            continue
        for bone in reported:
            r = np.array(bone["corner_mm"]) - np.array([d["origin"] for d in found])
            a = np.array([d["axis"] for d in found])
            dist = np.linalg.norm(r - np.sum(r * a, axis=1)[:, None] * a, axis=1)
            assert abs(dist.min() - R) < 1e-6
    assert record["machining"]["volumes"]["removed_by_rounds_and_dogbones"] == pytest.approx(
        record["kinematic"]["dogbone_volume_mm3"], rel=1e-6
    )
