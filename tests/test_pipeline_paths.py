"""Pipeline paths the README promises, end to end on real geometry: the README's clearance example and
`verify --gap`, clearance with fillet, the kinematic retries, --protect, --units, --mode de, and the
determinism of a whole design.  Checks use other code than the design's (OCCT distances, hand-made
meshes, plane distances), so a wrong design cannot pass by agreeing with itself.
"""

from __future__ import annotations

import functools
import itertools
import json
from pathlib import Path

import build123d as bd
import numpy as np
import pytest
import trimesh
from OCP.BRepExtrema import BRepExtrema_DistShapeShape

import core
from tests.cli_run import run_cli

GAP = 0.2  # mm, the README's clearance


def _solids(step: Path) -> list:
    return list(bd.import_step(str(step)).solids())


def _distance(a, b) -> float:
    ext = BRepExtrema_DistShapeShape(a.wrapped, b.wrapped)
    assert ext.IsDone()
    return float(ext.Value())


def _strip_times(x):
    """The record without what may differ between two identical runs (timings, load times, a check's seconds)."""
    if isinstance(x, dict):
        return {k: _strip_times(v) for k, v in x.items() if k not in ("timings", "load_time", "seconds")}
    if isinstance(x, list):
        return [_strip_times(v) for v in x]
    return x


@pytest.fixture(scope="module")
def readme_design(tmp_path_factory):
    """The README's example: `design sphere --preset octa6 --out DIR --clearance 0.2`."""
    from core.cli import main

    out = tmp_path_factory.mktemp("sphere6")
    assert main(["design", "sphere", "--preset", "octa6", "--out", str(out), "--clearance", str(GAP)]) == 0
    return out, json.loads((out / "design.json").read_text())


def test_readme_clearance_example_keeps_mating_faces_exactly_apart(readme_design):
    out, record = readme_design
    assert record["valid"] and record["inputs"]["clearance"] == GAP
    parts = _solids(out / "assembly.step")
    assert len(parts) == 6
    graph = {tuple(p) for p in record["contact_graph"]}
    assert len(graph) >= 5
    for i, j in itertools.combinations(range(6), 2):
        d = _distance(parts[i], parts[j])
        assert d >= GAP - 1e-5, f"parts {i + 1} and {j + 1} are {d} mm apart, closer than the clearance"
        if (i, j) in graph:  # neighbours: their mating planes were moved back by c/2 each
            assert abs(d - GAP) < 1e-4, f"neighbours {i + 1} and {j + 1} are {d} mm apart"


def test_verify_gap_sees_the_played_contacts(readme_design, capsys, tmp_path):
    out, record = readme_design
    dirs = tmp_path / "dirs.json"
    dirs.write_text(json.dumps({"directions": record["directions"]}))
    step = str(out / "assembly.step")
    rc, text, err = run_cli(capsys, "verify", step, "--directions", str(dirs), "--gap", str(GAP), "--json")
    assert rc == 0, err
    rep = json.loads(text)
    assert rep["unique_coordinate_motion"] and rep["matches_directions"]
    # without the gap the parts touch nowhere: no contact holds them, so the motion is not unique
    rc, text, _ = run_cli(capsys, "verify", step, "--directions", str(dirs), "--json")
    assert rc == 1 and not json.loads(text)["unique_coordinate_motion"]


def test_clearance_with_fillet_rounds_edges_and_keeps_the_motion():
    res = core.design("box", parts=3, clearance=GAP, fillet=1.0)
    assert res.valid, res.reason
    rounded = res.record["realization"]["checks"]["fillet"]
    assert rounded["radius"] == 1.0 and rounded["filleted_edges"]
    # a box cut by planes has only planar faces: every other face is a round
    kinds = {f.geom_type for p in res.parts for f in p.faces()}
    assert kinds - {bd.GeomType.PLANE}, kinds
    # the rounds face each other across the gap but are no contacts: the verdict is on the planar ones
    again = core.verify(list(res.parts), directions=res.record["directions"], gap=GAP, curved=False)
    assert again.unique_coordinate_motion, again.reason
    for i, j in itertools.combinations(range(3), 2):
        assert _distance(res.parts[i], res.parts[j]) >= GAP - 1e-5


def test_failed_candidates_trigger_a_kinematic_rerun(monkeypatch):
    """When every candidate of a search fails on the real geometry, the search runs again with another seed."""
    import core.kinematic_design.kinematic as kinematic
    import core.realize as realize_pkg
    from core.pipeline import SEED_STRIDE
    from core.realize import RealizationError

    real_search, real_realize = kinematic.design_kinematic, realize_pkg.realize
    seeds: list[int] = []

    @functools.wraps(real_search)  # the pipeline passes each stage the options its signature names
    def counted_search(*args, **kwargs):
        seeds.append(kwargs["seed"])
        return real_search(*args, **kwargs)

    @functools.wraps(real_realize)
    def first_search_fails(*args, **kwargs):
        if len(seeds) == 1:
            raise RealizationError("injected: every candidate of the first search fails")
        return real_realize(*args, **kwargs)

    monkeypatch.setattr(kinematic, "design_kinematic", counted_search)
    monkeypatch.setattr(realize_pkg, "realize", first_search_fails)
    res = core.design("sphere", preset="planar3", kinematic_retries=1)
    assert res.valid, res.reason
    assert seeds == [0, SEED_STRIDE]
    tried = res.record["candidates_tried"]
    first = [t for t in tried if t["seed"] == 0]
    assert first and all(t["reason"].startswith("injected") for t in first)
    assert any(t["seed"] == SEED_STRIDE and t["result"] == "valid" for t in tried)
    assert len(res.record["kinematic_reruns"]) == 1
    assert core.verify(list(res.parts), directions=res.record["directions"]).unique_coordinate_motion


def _plane_distance(record, i: int, j: int, point) -> float:
    """Distance (mm) from point to the cone plane Pi_ij through the design's centre C (normal t_i - t_j)."""
    c = np.array(record["sphere"]["center"])
    t = np.array(record["directions"], dtype=float)
    n = (t[i] - t[j]) / np.linalg.norm(t[i] - t[j])
    return abs(float(n @ (np.asarray(point) - c)))


def test_protect_moves_the_interface_away(capsys, tmp_path):
    """A ball on the face between parts 1 and 2, 30 mm out from C: protected, that plane leaves it."""
    plain = tmp_path / "plain"
    rc, _, err = run_cli(capsys, "design", "sphere", "--preset", "tetra4", "--stage", "kinematic", "--out", str(plain))
    assert rc == 0, err
    base = json.loads((plain / "design.json").read_text())
    t = np.array(base["directions"], dtype=float)
    u = (t[0] + t[1]) / np.linalg.norm(t[0] + t[1])  # in Pi_01 (|t_0| = |t_1|) and inside F_0 and F_1
    ball = np.array(base["sphere"]["center"]) + 30.0 * u
    radius = 6.0
    assert _plane_distance(base, 0, 1, ball) < 1e-9
    guarded = tmp_path / "guarded"
    arg = ",".join(f"{x:.6f}" for x in ball) + f",{radius}"
    rc, _, err = run_cli(
        capsys,
        "design",
        "sphere",
        "--preset",
        "tetra4",
        "--stage",
        "kinematic",
        f"--protect={arg}",
        "--out",
        str(guarded),
    )  # = form: the ball may start with "-"
    assert rc == 0, err
    rec = json.loads((guarded / "design.json").read_text())
    assert rec["inputs"]["protect"] is not None
    assert _plane_distance(rec, 0, 1, ball) > radius, "the cut plane still runs through the protected ball"


def test_units_scale_a_mesh(capsys, tmp_path):
    box = trimesh.creation.box(extents=(4.0, 3.0, 2.0))  # a mesh in cm
    path = tmp_path / "box.stl"
    box.export(str(path))
    got = {}
    for units in ("mm", "cm"):
        out = tmp_path / units
        rc, _, err = run_cli(
            capsys, "design", str(path), "--parts", "3", "--stage", "kinematic", "--units", units, "--out", str(out)
        )
        assert rc == 0, err
        got[units] = json.loads((out / "design.json").read_text())["inputs"]["shape_info"]
    assert got["mm"]["volume"] == pytest.approx(24.0, rel=1e-9)
    assert got["cm"]["volume"] == pytest.approx(24000.0, rel=1e-9)
    size = np.subtract(got["cm"]["bbox_max"], got["cm"]["bbox_min"])
    assert np.allclose(size, [40.0, 30.0, 20.0])


def test_mode_de_designs_a_valid_model(capsys, tmp_path):
    rc, text, err = run_cli(
        capsys,
        "design",
        "sphere",
        "--preset",
        "planar3",
        "--stage",
        "kinematic",
        "--mode",
        "de",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert rc == 0, err
    rec = json.loads((tmp_path / "design.json").read_text())
    assert rec["inputs"]["mode"] == "de" and rec["kinematic"]["mode"] == "de"
    assert rec["valid"]


def test_the_whole_pipeline_is_deterministic(tmp_path):
    first = core.design("sphere", preset="planar3")
    second = core.design("sphere", preset="planar3")
    assert first.valid and second.valid
    a = json.loads(json.dumps(first.record, default=str))
    b = json.loads(json.dumps(second.record, default=str))
    assert _strip_times(a) == _strip_times(b)
    vols = [[p.volume for p in r.parts] for r in (first, second)]
    assert vols[0] == vols[1]
