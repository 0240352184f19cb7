"""`coordasm verify` end to end: JSON contract, exit codes, and one clear line for bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import build123d as bd
import pytest

from core.cli import main
from tests.peg_assembly import peg_assembly

JSON_KEYS = {
    "unique_coordinate_motion",
    "deadlock",
    "coordinate",
    "unique",
    "dof",
    "reason",
    "motion",
    "matches_directions",
    "contacts",
}


def _dirs(tmp: Path, dirs, name="dirs.json") -> Path:
    p = tmp / name
    p.write_text(json.dumps({"directions": dirs}))
    return p


@pytest.fixture(scope="module")
def peg_step(tmp_path_factory) -> Path:
    return peg_assembly(tmp_path_factory.mktemp("peg"))


def run(args, capsys):
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_json_contract_and_exit_zero(peg_step, tmp_path, capsys):
    rc, out, _ = run(
        ["verify", str(peg_step), "--directions", str(_dirs(tmp_path, [[0, 0, 1], [0, 0, -1]])), "--json"], capsys
    )
    d = json.loads(out)
    assert rc == 0 and JSON_KEYS <= set(d)
    assert d["unique_coordinate_motion"] and d["matches_directions"] and d["dof"] == 1
    assert len(d["motion"]) == 2 and all(len(tw) == 6 for tw in d["motion"])
    assert d["motion"][1] == [0.0] * 6  # last part fixed
    c = d["contacts"]
    assert c["blocking"] == 0 and c["sliding"] > 0 and c["separating"] > 0 and "1-2" in c["by_pair"]
    assert d["labels"] == ["peg", "block"]


def test_no_verdict_exits_one_with_reason(peg_step, tmp_path, capsys):
    rc, out, _ = run(["verify", str(peg_step), "--directions", str(_dirs(tmp_path, [[1, 0, 0], [0, 0, -1]]))], capsys)
    assert rc == 1 and "verdict: NO" in out and "does not match" in out


def test_human_output_names_motion(peg_step, capsys):
    rc, out, _ = run(["verify", str(peg_step)], capsys)
    assert rc == 0 and "verdict: YES" in out and "peg" in out and "disassembly DOF: 1" in out


def test_console_script_runs():
    exe = Path(sys.executable).with_name("coordasm")
    res = subprocess.run([str(exe), "verify", "--help"], capture_output=True, encoding="utf-8", errors="replace")
    assert res.returncode == 0 and "--directions" in res.stdout


def _one_line_error(rc, err, *needles):
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    for n in needles:
        assert n in lines[0], lines[0]


def test_bad_input_missing_file(tmp_path, capsys):
    _one_line_error(*run(["verify", str(tmp_path / "nope.step")], capsys)[::2], "nope.step")


def test_bad_input_unreadable_and_empty(tmp_path, capsys):
    junk = tmp_path / "junk.step"
    junk.write_text("this is not STEP")
    rc, _, err = run(["verify", str(junk)], capsys)
    _one_line_error(rc, err, "junk.step")


def test_bad_input_single_part(tmp_path, capsys):
    p = tmp_path / "one.step"
    bd.export_step(bd.Solid.make_box(1, 1, 1), str(p))
    _one_line_error(*run(["verify", str(p)], capsys)[::2], "at least 2 parts")


@pytest.mark.parametrize(
    "dirs,needle",
    [
        ([[0, 0, 1]], "2 parts"),
        ([[0, 0, 0], [0, 0, 0]], "every direction is zero"),
        ([[0, 0, float("nan")], [0, 0, 1]], "NaN"),
        ([[0, 0, 1], [0, 0, 1]], "same"),
    ],
)
def test_bad_directions(peg_step, tmp_path, capsys, dirs, needle):
    p = tmp_path / "d.json"
    p.write_text(json.dumps({"directions": dirs}))  # a NaN is written as the bare token NaN
    _one_line_error(*run(["verify", str(peg_step), "--directions", str(p)], capsys)[::2], needle)


def test_bad_directions_file(peg_step, tmp_path, capsys):
    p = tmp_path / "d.json"
    p.write_text("{not json")
    _one_line_error(*run(["verify", str(peg_step), "--directions", str(p)], capsys)[::2], "JSON")


def test_overlapping_parts(tmp_path, capsys):
    a = bd.Solid.make_box(10, 10, 10)
    b = bd.Solid.make_box(10, 10, 10).moved(bd.Location((5, 0, 0)))
    p = tmp_path / "overlap.step"
    bd.export_step(bd.Compound(children=[a, b]), str(p))
    _one_line_error(*run(["verify", str(p)], capsys)[::2], "overlap")
