"""`coordasm demo` end to end: the bundled bunny in three parts, written and proved.

The written assembly is read back and verified again here (core.verify on the STEP's solids), so the demo
cannot pass on its own say-so."""

from __future__ import annotations

import json

import build123d as bd

import core
from core.cli.demo_cmd import BUNNY_DIRECTIONS
from tests.cli_run import run_cli


def test_demo_designs_and_writes_a_valid_bunny(capsys, tmp_path):
    out = tmp_path / "demo"
    rc, text, err = run_cli(capsys, "demo", "--out", str(out), "--json")
    assert rc == 0, err
    summary = json.loads(text)
    assert summary["valid"], summary.get("reason")
    record = json.loads((out / "design.json").read_text())
    assert record["valid"] and len(record["parts"]) == 3
    parts = list(bd.import_step(str(out / "assembly.step")).solids())
    assert len(parts) == 3
    report = core.verify(parts, directions=BUNNY_DIRECTIONS)
    assert report.unique_coordinate_motion, report.reason
    assert (out / "assembly_exploded.step").is_file()
    assert sorted(p.name for p in out.glob("*.stl")), "the demo writes STL parts too"
