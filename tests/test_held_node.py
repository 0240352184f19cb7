"""Issue 15: a held post with four beams at one height, realized by the held-node partition and verified
end to end (CLI -> STEP -> core.verify), plus the refusals that stay."""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest

import core
from tests.cli_run import run_cli as _run
from core.joints.gallery import _level_beam, joint_post2, joint_post4_held
from core.joints.held_node import HeldNodeError, houses_beams, needs_held_node
from core.joints.members import Member, joint_from_members

BEAM_DIRS = [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]


def test_held_node_is_chosen_only_without_a_cone_cell():
    assert needs_held_node([[0, 0, 0]] + BEAM_DIRS)
    assert not needs_held_node([[0, 0, 0], [1, 0, 0], [0, 1, 0]])  # joint_post2: the post has a cell
    assert not needs_held_node(joint_from_members(joint_post2()).directions)
    assert houses_beams(joint_from_members(joint_post2()))  # ... but its beams are housed in the post
    assert not houses_beams(joint_from_members(joint_post4_held()))  # no cone cell: mortises, not housings


def test_post_with_four_beams_end_to_end(tmp_path, capsys):
    out = tmp_path / "post4"
    # teeth, mortise walls and tenons are sized by tau: the thin rule passes without --allow-thin
    rc, stdout, err = _run(capsys, "design", "joint_post4_held", "--out", str(out), "--json")
    assert rc == 0, err
    summary = json.loads(stdout)
    assert summary["valid"] and summary["held"] == [True, False, False, False, False]
    record = json.loads((out / "design.json").read_text())
    kin = record["kinematic"]
    assert kin["partition"] == "held node" and "no cell" in kin["why"] and kin["translation_dof"] == 1
    assert record["tiling"]["ok"] and abs(record["tiling"]["volume_rel_error"]) < 1e-6
    assert record["finite_motion"]["ok"] and record["thin_material"]["ok"]
    assert not record["thin_material"]["thin_parts"]
    tau = record["thin_material"]["tau"]
    assert all(min(t["width_mm"], t["depth_mm"], t["height_mm"]) >= tau for t in kin["teeth"])
    # the exported B-rep, read back and judged by Algorithm 1 alone
    solids = bd.import_step(str(out / "assembly.step")).solids()
    assert len(solids) == 5 and all(s.is_valid for s in solids)
    dirs = np.array([[0, 0, 0]] + BEAM_DIRS, dtype=float)
    order = sorted(range(5), key=lambda k: -solids[k].volume)  # the post is the largest part
    post = solids[order[0]]
    beams = []
    for t in BEAM_DIRS:  # each beam is the part reaching furthest along its direction
        beams.append(max((s for s in solids if s is not post), key=lambda s: float(np.dot(tuple(s.center()), t))))
    rep = core.verify([post] + beams, directions=dirs)
    assert rep.unique_coordinate_motion, rep.reason
    d = rep.to_dict()
    assert d["matches_directions"] is True and d["contacts"]["blocking"] == 0
    # every beam touches the post (mortise) and its two neighbours (teeth), never the opposite beam
    pairs = set(d["contacts"]["by_pair"])
    assert pairs == {"1-2", "1-3", "1-4", "1-5", "2-3", "3-4", "4-5", "2-5"}
    # the teeth tie the amplitudes: beam +x twice as fast as the others is not this assembly's motion
    fast_x = dirs.copy()
    fast_x[1] *= 2.0
    assert not core.verify([post] + beams, directions=fast_x).to_dict()["matches_directions"]


def test_repeated_direction_keeps_its_clear_refusal(tmp_path, capsys):
    dfile = tmp_path / "dirs.json"
    dfile.write_text(json.dumps({"directions": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, -1, 0]]}))
    rc, _, err = _run(capsys, "design", "joint_post4_held", "--out", str(tmp_path / "x"), "--directions", str(dfile))
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "directions 2 and 4 are the same" in err and "Traceback" not in err


def test_fillet_is_refused_for_a_held_node(tmp_path, capsys):
    rc, _, err = _run(capsys, "design", "joint_post4_held", "--out", str(tmp_path / "x"), "--fillet", "1")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--fillet" in err and "held node" in err
    assert not (tmp_path / "x").exists()


def test_beams_at_three_heights_are_refused_with_one_line():
    members = joint_post4_held()
    members[2] = Member(_level_beam(90.0, 180, 200, 80.0), "beam +y high")
    members[4] = Member(_level_beam(270.0, 180, 20, 80.0), "beam -y low")
    with pytest.raises(HeldNodeError, match="at 3 heights"):
        core.design(members)


def test_flat_cross_of_four_rails_end_to_end(tmp_path):
    """No post: the cone graph is flexible (DOF 2), the bar through the node makes it rigid (DOF 1)."""
    from core.joints.gallery import joint_cross4_flat
    from core.model.cones import cone_partition
    from core.model.rigidity import translation_dof

    joint = joint_from_members(joint_cross4_flat())
    cones = cone_partition(joint.directions, joint.node)
    assert translation_dof(cones.directions, cones.pairs) == 2
    result = core.design(joint_cross4_flat())
    assert result.valid, result.reason
    kin = result.record["kinematic"]
    assert kin["partition"] == "flat cross" and kin["translation_dof"] == 1 and [1, 3] in kin["contact_graph"]
    assert result.record["tiling"]["ok"] and result.record["finite_motion"]["ok"]
    assert result.record["thin_material"]["ok"]
    result.export(tmp_path / "cross")
    solids = bd.import_step(str(tmp_path / "cross" / "assembly.step")).solids()
    beams = [max(solids, key=lambda s: float(np.dot(tuple(s.center()), t))) for t in BEAM_DIRS]
    rep = core.verify(beams, directions=BEAM_DIRS)
    assert rep.unique_coordinate_motion, rep.reason
    assert "1-3" in rep.to_dict()["contacts"]["by_pair"]  # the opposite pair touches (the bar)


def test_flat_cross_recognition():
    from core.joints.flat_cross import is_flat_cross

    assert is_flat_cross(BEAM_DIRS)
    assert not is_flat_cross([[1, 0, 0], [-1, 0, 0], [1, 0, 0], [-1, 0, 0]])  # one line: left to the refusal
    assert not is_flat_cross([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1]])  # not coplanar
    assert not is_flat_cross([[1, 0, 0], [0, 1, 0], [-1, -1, 0], [1, 1, 0]])  # coplanar, not opposite pairs
