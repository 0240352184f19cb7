"""Issue 15, second round: the held node's sizes keep the thin rule by construction (hand-computed), beams
at two heights realized and verified from the exported STEP, and a post with four beams designed with a
clearance in the cnc3 process, its gaps measured and its parts judged by the independent cnc3 checker."""

from __future__ import annotations

import json
import math

import build123d as bd
import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepExtrema import BRepExtrema_DistShapeShape

import core
from core.joints.gallery import BEAM, POST, _box, _level_beam, joint_post4_held
from core.joints.held_node import TOOTH_DEPTH, HeldNodeError, held_node_parts, tooth_size
from core.joints.members import Member, joint_from_members
from tests.cli_run import run_cli as _run

BEAM_DIRS = [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]
TAU_GALLERY = 0.02 * math.sqrt(360**2 + 360**2 + 300**2)  # 2 % of the post4 joints' bbox diagonal


def _by_direction(solids, dirs):
    """The post (largest) and, per direction, the part reaching furthest along it."""
    post = max(solids, key=lambda s: s.volume)
    rest = [s for s in solids if s is not post]
    return post, [max(rest, key=lambda s: float(np.dot(tuple(s.center()), t))) for t in dirs]


def _distance(a, b) -> float:
    d = BRepExtrema_DistShapeShape(a.wrapped, b.wrapped)
    assert d.IsDone()
    return d.Value()


def test_tooth_size_is_thirds_of_the_interface():
    # a 60 mm channel between perpendicular beams: the cone plane meets its edge at 30 sqrt 2 mm
    lam = 30 * math.sqrt(2)
    s0, s1, depth = tooth_size(lam, 11.8, (0, 1))
    assert s0 == pytest.approx(lam / 3) and s1 - s0 == pytest.approx(lam / 3)
    assert depth == pytest.approx(TOOTH_DEPTH * lam / 3) and s1 + depth < lam  # stays in the channel
    assert min(s0, s1 - s0, depth, lam - s1) >= 11.8
    with pytest.raises(HeldNodeError, match="too small for teeth of 15 mm") as exc:
        tooth_size(lam, 15.0, (0, 1))
    assert "\n" not in str(exc.value)


def test_gallery_post_sizes_keep_tau():
    """joint_post4_held (120 mm post, 80 mm beams): mortises 60 mm wide leave 30 mm walls and every tooth
    is 10 sqrt 2 mm wide (a third of 30 sqrt 2), all >= tau; the old 60 mm post (30 mm mortises, 15 sqrt 2
    mm interfaces: 7 mm teeth) is refused with one line."""
    joint = joint_from_members(joint_post4_held())
    node = held_node_parts(joint, TAU_GALLERY)
    post = node.parts[node.held]
    assert post.volume == pytest.approx(POST**2 * 300 - (2 * POST * 60 - 60 * 60) * BEAM / 2)
    for t in node.record["teeth"]:
        assert t["width_mm"] == pytest.approx(10 * math.sqrt(2)) and t["height_mm"] == pytest.approx(BEAM / 2)
        assert t["depth_mm"] == pytest.approx(TOOTH_DEPTH * 10 * math.sqrt(2))
        assert min(t["width_mm"], t["depth_mm"], t["height_mm"]) >= TAU_GALLERY
    assert (POST - 60) / 2 >= TAU_GALLERY  # the post's walls beside each mortise
    thin_post = [Member(_box(-30, -30, 0, 30, 30, 300), "post", held=True)] + [
        Member(_level_beam(a, 180, 120), f"beam {a}") for a in (0.0, 90.0, 180.0, 270.0)
    ]
    with pytest.raises(HeldNodeError) as exc:
        core.design(thin_post)
    assert "--min-thickness" in str(exc.value) and "\n" not in str(exc.value)


def test_two_heights_end_to_end(tmp_path, capsys):
    """Pairs at two heights (the second 90 degrees around, 1.5 sections up): the teeth live between the
    heights, the held post keeps both mortise pairs; Algorithm 1 on the exported STEP alone."""
    out = tmp_path / "two"
    rc, stdout, err = _run(capsys, "design", "joint_post4_two_heights", "--out", str(out), "--json")
    assert rc == 0, err
    record = json.loads((out / "design.json").read_text())
    kin = record["kinematic"]
    assert kin["heights"] == 2 and kin["translation_dof"] == 1 and record["thin_material"]["ok"]
    assert record["stability"]["support"] == "held parts (zero directions)"
    solids = bd.import_step(str(out / "assembly.step")).solids()
    assert len(solids) == 5 and all(s.is_valid for s in solids)
    post, beams = _by_direction(solids, BEAM_DIRS)
    dirs = np.array([[0, 0, 0]] + BEAM_DIRS, dtype=float)
    rep = core.verify([post] + beams, directions=dirs)
    assert rep.unique_coordinate_motion, rep.reason
    d = rep.to_dict()
    assert d["matches_directions"] is True and d["contacts"]["blocking"] == 0
    # each height's pair meets in its own mortise (2-4, 3-5); neighbours meet by their teeth between them
    assert {"2-4", "3-5", "2-3", "3-4", "4-5", "2-5"} <= set(d["contacts"]["by_pair"])
    fast_x = dirs.copy()
    fast_x[1] *= 2.0  # the +x beam twice as fast: the teeth forbid it
    assert not core.verify([post] + beams, directions=fast_x).to_dict()["matches_directions"]


def test_post4_with_clearance_in_cnc3(tmp_path, capsys):
    """--clearance 0.2 --process cnc3 --tool-radius 3: gaps of 0.2 mm measured here on the exported parts,
    the mortise rounds R, and the independent checker passes every part in the setups the design wrote."""
    from core.fabrication.cnc3 import check_assembly

    out = tmp_path / "cnc"
    rc, stdout, err = _run(
        capsys,
        "design",
        "joint_post4_held",
        "--out",
        str(out),
        "--clearance",
        "0.2",
        "--process",
        "cnc3",
        "--tool-radius",
        "3",
        "--json",
    )
    assert rc == 0, err
    record = json.loads((out / "design.json").read_text())
    assert record["machining"]["ok"] and all(p["machining"]["check_ok"] for p in record["parts"])
    assert record["clearance"]["ok"] and record["verification"]["unique_coordinate_motion"]
    assert record["stability"]["holds"] is True
    assert len(list((out / "cnc").glob("*.step"))) == 5
    solids = bd.import_step(str(out / "assembly.step")).solids()
    post, beams = _by_direction(solids, BEAM_DIRS)
    # the beams keep exactly C off the post and off their neighbours; opposite beams never come closer
    for k, b in enumerate(beams):
        assert _distance(post, b) == pytest.approx(0.2, abs=1e-5)
        assert _distance(b, beams[(k + 1) % 4]) == pytest.approx(0.2, abs=1e-5)
        assert _distance(b, beams[(k + 2) % 4]) >= 0.2 - 1e-5
    # the post's mortises are rounded along the beams: cylinders of radius R whose axes are x or y
    radii = [
        BRepAdaptor_Surface(f.wrapped).Cylinder().Radius() for f in post.faces() if f.geom_type == bd.GeomType.CYLINDER
    ]
    assert radii and all(r == pytest.approx(3.0) for r in radii)
    shape = joint_from_members(joint_post4_held()).shape
    order = [post] + beams  # part order of the design: post, +x, +y, -x, -y
    setups = [p["machining"]["setups"] for p in record["parts"]]
    rep = check_assembly(order, shape, setups, 3.0, clearance=0.2)
    assert rep.ok, [p.problems[:2] for p in rep.parts]
    rep = core.verify(order, directions=[[0, 0, 0]] + BEAM_DIRS, gap=0.2, curved=False)
    assert rep.unique_coordinate_motion and rep.to_dict()["matches_directions"] is True
