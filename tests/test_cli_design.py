"""`coordasm design` / `demo`: bad input exits 2 with one line and writes nothing; kinematic and full runs."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from tests.cli_run import run_cli as _run


def _bad(capsys, tmp_path, *argv, match: str):
    out_dir = tmp_path / "out"
    rc, out, err = _run(capsys, "design", *argv, "--out", str(out_dir))
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert match in lines[0], lines[0]
    assert not out_dir.exists()  # nothing written
    assert not list(tmp_path.glob(".coordasm-*"))


def _dirs(tmp_path, dirs, name="d.json") -> str:
    p = tmp_path / name
    p.write_text(json.dumps({"directions": dirs}))
    return str(p)


def _mesh(tmp_path, name, v, f) -> str:
    path = tmp_path / name
    trimesh.Trimesh(v, f, process=False).export(str(path))
    return str(path)


PLANAR3 = [[0.0, 1.0, 0.0], [-0.8660254, -0.5, 0.0], [0.8660254, -0.5, 0.0]]


def test_bad_inputs_exit_2_one_line_nothing_written(capsys, tmp_path):
    _bad(capsys, tmp_path, str(tmp_path / "missing.stl"), "--parts", "3", match="does not exist")
    ico = trimesh.creation.icosphere(3, radius=20.0)
    v, f = np.array(ico.vertices), np.array(ico.faces)
    open_f = f[v[f].mean(axis=1)[:, 2] < 8.0]
    from core.io.mesh import boundary_edge_count

    _bad(
        capsys,
        tmp_path,
        _mesh(tmp_path, "open.obj", v, open_f),
        "--parts",
        "3",
        match=f"open boundary of {boundary_edge_count(open_f)} edges",
    )
    (tmp_path / "empty.stl").write_bytes(b"")
    _bad(capsys, tmp_path, str(tmp_path / "empty.stl"), "--parts", "3", match="empty")
    poked = v.copy()
    poked[int(np.argmax(v[:, 2]))] = [1.3, -0.9, -50.0]
    _bad(capsys, tmp_path, _mesh(tmp_path, "poked.obj", poked, f), "--parts", "3", match="self-intersecting")
    _bad(
        capsys,
        tmp_path,
        "sphere",
        "--directions",
        _dirs(tmp_path, PLANAR3),
        "--parts",
        "4",
        match="has 3 directions but --parts is 4",
    )
    _bad(
        capsys,
        tmp_path,
        "sphere",
        "--directions",
        _dirs(tmp_path, [[0, 0, 1], [0, 0, 0], [1, 0, 0], [0, 0, 0]]),
        match="directions 2 and 4 are the same",
    )
    nan = tmp_path / "nan.json"
    nan.write_text('{"directions": [[0, 0, 1], [NaN, 0, 0], [1, 0, 0]]}')
    _bad(capsys, tmp_path, "sphere", "--directions", str(nan), match="NaN")
    _bad(capsys, tmp_path, "sphere", "--directions", _dirs(tmp_path, [[0, 0, 1]]), match="at least 2 parts")
    _bad(capsys, tmp_path, "sphere", "--preset", "cube9", match="unknown direction preset")
    _bad(capsys, tmp_path, "sphere", "--parts", "3", "--formats", "step,dwg", match="unknown format")
    _bad(capsys, tmp_path, "sphere", match="give the directions")
    _bad(capsys, tmp_path, "sphere", "--parts", "three", match="invalid int value")
    _bad(capsys, tmp_path, "sphere", "--parts", "3", "--clearance", "-1", match="clearance")
    _bad(capsys, tmp_path, "teapot", "--parts", "3", match="neither a shape file nor a built-in")


def test_stage_kinematic_writes_design_json(capsys, tmp_path):
    out_dir = tmp_path / "kin"
    rc, out, err = _run(
        capsys, "design", "sphere", "--preset", "planar3", "--stage", "kinematic", "--out", str(out_dir), "--json"
    )
    assert rc == 0, err
    summary = json.loads(out)
    assert summary["valid"] is True and summary["stage"] == "kinematic"
    assert summary["written"]["design_json"] == str(out_dir / "design.json")
    assert set(summary["timings"]) >= {"init", "kinematic", "total"}
    assert sorted(p.name for p in out_dir.iterdir()) == ["design.json"]
    rec = json.loads((out_dir / "design.json").read_text())
    assert rec["inputs"]["stage"] == "kinematic" and len(rec["directions"]) == 3
    assert rec["sphere"]["radius"] > 0 and rec["contact_graph"] == [[0, 1], [0, 2], [1, 2]]
    assert rec["interface"]["pairs"] and rec["kinematic"]["valid"] is True
    assert set(rec["versions"]) >= {"coordasm", "build123d", "OCP", "numpy", "scipy"}


def test_beam_node_designs_with_its_own_directions(capsys, tmp_path):
    """A built-in beam node needs no --directions: every beam moves out along its own axis."""
    from core.shapes import BUILTIN_DIRECTIONS

    out_dir = tmp_path / "node"
    rc, out, err = _run(capsys, "design", "joint_corner3", "--stage", "kinematic", "--out", str(out_dir), "--json")
    assert rc == 0, err
    rec = json.loads((out_dir / "design.json").read_text())
    assert rec["inputs"]["directions_source"] == {"kind": "builtin", "shape": "joint_corner3"}
    own = np.array(BUILTIN_DIRECTIONS["joint_corner3"], float)
    own /= np.linalg.norm(own, axis=1)[:, None]
    assert np.allclose(np.array(rec["directions"]), own)


def test_full_design_on_sphere_end_to_end(capsys, tmp_path):
    import build123d as bd

    from core.verifier import verify

    out_dir = tmp_path / "full"
    rc, out, err = _run(
        capsys,
        "design",
        "sphere",
        "--directions",
        _dirs(tmp_path, PLANAR3),
        "--out",
        str(out_dir),
        "--formats",
        "step,stl",
        "--explode",
        "20",
        "--json",
    )
    assert rc == 0, err
    summary = json.loads(out)
    assert summary["valid"] is True
    assert summary["verification"]["unique_coordinate_motion"] is True
    assert set(summary["timings"]) >= {"init", "kinematic", "realize", "total"}
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == ["assembly.step", "assembly_exploded.step", "design.json", "part_1.stl", "part_2.stl", "part_3.stl"]
    back = bd.import_step(str(out_dir / "assembly.step"))
    kids = list(back.children)
    assert [k.label for k in kids] == ["part_1", "part_2", "part_3"]
    assert sum(k.volume for k in kids) == pytest.approx(4 / 3 * np.pi * 50**3, rel=1e-5)
    rec = json.loads((out_dir / "design.json").read_text())
    assert rec["valid"] is True and rec["verification"]["unique_coordinate_motion"] is True
    assert [p["label"] for p in rec["parts"]] == ["part_1", "part_2", "part_3"]
    # the file itself passes Algorithm 1 with the requested directions (after a STEP write and read)
    assert verify(str(out_dir / "assembly.step"), directions=PLANAR3).unique_coordinate_motion


def test_failed_design_exits_1_and_writes_nothing(capsys, tmp_path):
    out_dir = tmp_path / "fail"
    out_dir.mkdir()
    earlier = '{"format": "coordasm-design/1", "written": ["design.json"]}'
    (out_dir / "design.json").write_text(earlier)  # an earlier design stays as it was
    cube = [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]  # flexible contact graph
    rc, out, err = _run(capsys, "design", "sphere", "--directions", _dirs(tmp_path, cube), "--out", str(out_dir))
    assert rc == 1
    assert "nothing written" in err and "flexible" in err
    assert sorted(p.name for p in out_dir.iterdir()) == ["design.json"]
    assert (out_dir / "design.json").read_text() == earlier


def test_next_candidate_tried_when_realized_parts_fail(monkeypatch, tmp_path):
    """A candidate whose parts do not verify (no teeth: plain cone cuts) is skipped for the next one."""
    import core.kinematic_design.kinematic as kinematic
    from core.pipeline import design

    real_design = kinematic.design_kinematic

    def with_bad_first(shape, directions, **kw):
        res = real_design(shape, directions, **kw)
        bare = copy.deepcopy(res.model)
        for p in bare.pairs:
            p.teeth = []
        res.candidates = [bare] + list(res.candidates[:1])
        res.model = bare
        return res

    monkeypatch.setattr(kinematic, "design_kinematic", with_bad_first)
    result = design("sphere", PLANAR3)
    tried = result.record["candidates_tried"]
    assert [t["result"] for t in tried] == ["verification failed", "valid"]
    assert result.valid and result.record["chosen_candidate"] == 1
    assert result.report.unique_coordinate_motion
    assert [p.label for p in result.parts] == ["part_1", "part_2", "part_3"]
    assert [c.name for c in result.cq_assembly().children] == ["part_1", "part_2", "part_3"]
    assert len(result.compound().children) == 3
    written = result.export(tmp_path / "api", formats=["step"])
    assert Path(written["step"]).is_file() and Path(written["design_json"]).is_file()


def test_demo_is_registered_and_its_bunny_is_bundled(capsys):
    from core.cli.demo_cmd import BUNNY, BUNNY_DIRECTIONS

    rc, out, err = _run(capsys, "demo", "--help")
    assert rc == 0 and "bunny" in out
    assert BUNNY.is_file() and BUNNY.stat().st_size < 300_000
    assert len(BUNNY_DIRECTIONS) == 3


def test_core_design_api_stays_callable_after_stage_imports():
    """Importing the stage modules must leave core.design (the pipeline API) callable."""
    import core
    import core.kinematic_design.kinematic  # noqa: F401
    import core.verifier  # noqa: F401

    result = core.design("sphere", preset="planar3", stage="kinematic")
    assert result.valid and result.stage == "kinematic" and result.parts == []
    assert result.record["contact_graph"] == [[0, 1], [0, 2], [1, 2]]
    import build123d as bd

    # a box resting on a box: free to lift and to slide, so not in deadlock and not unique
    report = core.verify([bd.Box(10, 10, 10), bd.Pos(0, 0, 10) * bd.Box(10, 10, 10)])
    assert not report.deadlock and not report.unique_coordinate_motion
