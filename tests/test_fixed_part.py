"""A zero direction holds a part; verdicts depend on relative motion only (issue 11, item 1).

The expected verdicts come from the hand-built assemblies (tests/assemblies.py), whose answers were
worked out by hand for one direction set: shifting every direction by the same vector (which makes
one of them zero) or scaling the set must not change them.
"""

from __future__ import annotations

import json
from pathlib import Path

import build123d as bd
import numpy as np
import pytest

import assemblies as A
import core
from tests.cli_run import run_cli as _run
from core.model.cones import DirectionsError, check_directions, cone_partition, held_parts


def _dirs(tmp_path: Path, dirs, name="d.json") -> str:
    p = tmp_path / name
    p.write_text(json.dumps({"directions": np.asarray(dirs, dtype=float).tolist()}))
    return str(p)


def _one_line(rc, err, needle):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1, err
    assert needle in lines[0], lines[0]
    assert "Traceback" not in err


# ------------------------------------------------------------------------------------ the rule itself


def test_zero_direction_is_held_and_tiny_ones_snap_to_zero():
    d = check_directions([[1, 0, 0], [0, 1, 0], [0, 0, 0]])
    assert held_parts(d) == [False, False, True]
    # 1e-10 of the largest is no tiny moving part: it is exactly zero, i.e. held
    snapped = check_directions([[1, 0, 0], [0, 1, 0], [1e-10, -1e-10, 0]])
    assert snapped[2].tolist() == [0.0, 0.0, 0.0] and held_parts(snapped) == [False, False, True]
    # 1e-8 of the largest is above the threshold: kept as given
    assert check_directions([[1, 0, 0], [0, 1, 0], [1e-8, 0, 0]])[2].tolist() == [1e-8, 0.0, 0.0]


@pytest.mark.parametrize(
    "dirs,needle",
    [
        ([[1, 0, 0], [0, 0, 0], [0, 0, 0]], "directions 2 and 3 are the same"),
        ([[0, 0, 0], [1, 0, 0], [1e-12, 0, 0]], "directions 1 and 3 are the same"),  # 1e-12 snaps to zero
        ([[0, 0, 0], [0, 0, 0]], "every direction is zero"),
        ([[0, 0, 0]] * 4, "every direction is zero"),
        ([[2, 1, 0]] * 3, "all 3 directions are the same"),
    ],
)
def test_refusals(dirs, needle):
    with pytest.raises(DirectionsError, match=needle):
        check_directions(dirs)


@pytest.mark.parametrize("scale", [1e200, 1e-13, 1e-300, 3e300])
def test_scale_free(scale):
    unit = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [-0.3, -0.4, 1.0]])
    d = check_directions(unit * scale)
    assert np.all(np.isfinite(np.linalg.norm(d, axis=1)))  # no norm overflows or underflows later
    assert 0.5 <= np.abs(d).max() < 1.0  # rescaled by a power of two
    ratio = d / np.abs(d).max()
    assert np.allclose(ratio, unit, rtol=1e-15, atol=0)  # every ratio kept
    assert held_parts(d) == [False, False, True, False]
    # an ordinary set is returned as given (designs stay identical)
    assert np.array_equal(check_directions(unit * 3.0), unit * 3.0)


def test_held_part_inside_the_hull_is_refused_clearly():
    beams = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 0]]  # a post among four beams
    with pytest.raises(DirectionsError, match="part 5 is held .* inside the convex hull"):
        cone_partition(beams, np.zeros(3))
    # on the hull it gets a cell, with the same neighbours whatever its place in the list
    assert cone_partition([[1, 0, 0], [0, 1, 0], [0, 0, 0]], np.zeros(3)).pairs == [(0, 1), (0, 2), (1, 2)]
    assert cone_partition([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.zeros(3)).pairs == [(0, 1), (0, 2), (1, 2)]


# ------------------------------------------------------------------------------- verify: relative motion


def _verdict(report):
    return (report.unique_coordinate_motion, report.unique, report.coordinate, report.matches_directions, report.dof)


@pytest.fixture(scope="module")
def wedges():
    """Three parts, unique coordinate motion along [[1,0,1],[0,1,1],[0,0,1]] (the base rises too)."""
    return A.example_3_4()


def test_verify_same_verdict_for_shifted_and_scaled_sets(wedges):
    d = wedges.directions
    expected = wedges.expected
    base = core.verify(wedges.solids, directions=d)
    assert base.unique_coordinate_motion == expected["unique_coordinate_motion"] is True
    # each part held in turn (zero last, first and in the middle), an arbitrary shift, and scaled sets
    variants = [
        d - d[2],
        d - d[0],
        d - d[1],
        d + [3.0, -7.0, 11.0],
        0.5 * (d - d[2]) - [0.25, 0.0, 0.0],
        (d - d[2]) * 1e200,
        (d - d[0]) * 1e-13,
    ]
    for v in variants:
        r = core.verify(wedges.solids, directions=v)
        assert _verdict(r) == _verdict(base), (v.tolist(), r.reason)
    # a request the parts cannot follow stays refused under every shift
    wrong = d[[1, 0, 2]]
    no = core.verify(wedges.solids, directions=wrong)
    assert not no.unique_coordinate_motion and no.matches_directions is False
    for shift in (wrong[2], wrong[0], np.array([5.0, 5.0, -2.0])):
        r = core.verify(wedges.solids, directions=wrong - shift)
        assert _verdict(r) == _verdict(no), r.reason


def test_drawer_held_either_way():
    """[[0,0,2],[0,0,1]] (issue: [[1,0,0],[0,0,0]] and [[0.5,0,0],[-0.5,0,0]]) for a peg in a block."""
    peg = A.square_peg()
    for dirs in ([[0, 0, 1], [0, 0, 0]], [[0, 0, 0.5], [0, 0, -0.5]], [[0, 0, 0], [0, 0, -1]], [[0, 0, 2], [0, 0, 1]]):
        r = core.verify(peg.solids, directions=dirs)
        assert r.unique_coordinate_motion and r.matches_directions, (dirs, r.reason)
    for dirs in ([[0, 0, -1], [0, 0, 0]], [[0, 0, 0], [0, 0, 1]], [[1, 0, 0], [0, 0, 0]]):
        r = core.verify(peg.solids, directions=dirs)
        assert not r.unique_coordinate_motion and r.matches_directions is False, (dirs, r.reason)


def test_cli_verify_json_motion_fed_back(wedges, tmp_path, capsys):
    step = tmp_path / "wedges.step"
    bd.export_step(bd.Compound(children=list(wedges.solids)), str(step))
    rc, out, _ = _run(capsys, "verify", str(step), "--json")
    motion = np.array(json.loads(out)["motion"])
    assert rc == 0 and motion[-1].tolist() == [0.0] * 6  # reported with the last part fixed
    rc, out, _ = _run(capsys, "verify", str(step), "--directions", _dirs(tmp_path, motion[:, :3]), "--json")
    d = json.loads(out)
    assert rc == 0 and d["unique_coordinate_motion"] and d["matches_directions"], d["reason"]
    # the hand-given directions, held first, via the CLI
    rc, out, _ = _run(
        capsys, "verify", str(step), "--directions", _dirs(tmp_path, wedges.directions - wedges.directions[0])
    )
    assert rc == 0 and "verdict: YES" in out
    for dirs, needle in (
        ([[0, 0, 0], [0, 0, 0], [1, 0, 0]], "directions 1 and 2 are the same"),
        ([[0, 0, 0]] * 3, "every direction is zero"),
        ([[1, 1, 1]] * 3, "all 3 directions are the same"),
    ):
        _one_line(*_run(capsys, "verify", str(step), "--directions", _dirs(tmp_path, dirs))[::2], needle)


# ------------------------------------------------------------------------- design: a part that stays put


def test_design_with_held_part_first_end_to_end(tmp_path, capsys):
    """Built-in box, part 1 held: valid, held in design.json and the summary, still in the exploded STEP."""
    out_dir = tmp_path / "held"
    dirs = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    rc, out, err = _run(
        capsys, "design", "box", "--directions", _dirs(tmp_path, dirs), "--out", str(out_dir), "--explode", "25"
    )
    assert rc == 0, (out, err)
    assert "part_1: volume" in out and "(stays put" in out.splitlines()[1]
    assert sum("stays put" in ln for ln in out.splitlines()) == 1
    assert out.splitlines()[2].endswith(", moves along [1, 0, 0]")  # each moving part says which way
    assert out.splitlines()[3].endswith(", moves along [0, 1, 0]")
    record = json.loads((out_dir / "design.json").read_text())
    assert record["valid"] and record["held"] == [True, False, False]
    assert [p["held"] for p in record["parts"]] == [True, False, False]
    # independent of the design code's record: verify the written B-rep under a shifted, scaled request
    rep = core.verify([str(out_dir / "assembly.step")], directions=(np.array(dirs) - [0.5, 0.5, 0]) * 1e-13)
    assert rep.unique_coordinate_motion, rep.reason
    # exploded STEP: the held part has not moved, the others moved 25 mm along their directions
    assembled = bd.import_step(str(out_dir / "assembly.step")).solids()
    exploded = bd.import_step(str(out_dir / "assembly_exploded.step")).solids()
    assert len(assembled) == len(exploded) == 3
    for k, (a, e) in enumerate(zip(assembled, exploded)):
        assert abs(a.volume - record["parts"][k]["volume"]) <= 1e-6 * a.volume  # same part order
        shift = np.array(tuple(e.bounding_box().center())) - np.array(tuple(a.bounding_box().center()))
        assert np.allclose(shift, 25.0 * np.array(dirs[k], dtype=float), atol=1e-6), (k, shift)


def test_design_api_held_part_last():
    result = core.design("box", directions=[[1, 0, 0], [0, 1, 0], [0, 0, 0]])
    assert result.valid and result.report.unique_coordinate_motion
    assert [p["held"] for p in result.record["parts"]] == [False, False, True]
    assert result.summary()["held"] == [False, False, True]
    # the final B-rep checked against the same motion stated with the first part held
    r = core.verify(list(result.parts), directions=[[0, 0, 0], [-1, 1, 0], [-1, 0, 0]])
    assert r.unique_coordinate_motion, r.reason


def test_design_cli_refusals(tmp_path, capsys):
    for dirs, needle in (
        ([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 0]], "part 5 is held"),
        ([[1, 0, 0], [0, 0, 0], [0, 1, 0], [1e-11, 0, 0]], "directions 2 and 4 are the same"),
    ):
        out_dir = tmp_path / "no"
        rc, out, err = _run(capsys, "design", "box", "--directions", _dirs(tmp_path, dirs), "--out", str(out_dir))
        _one_line(rc, err, needle)
        assert not out_dir.exists()
