"""Joints that hold by their faces (issue #10 item 7): the holding section of a design, checked against an
independent measurement on the B-rep, and the candidate ranking by sliding share and tooth section."""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps

import core
from core.fabrication.holding import holding_key, holding_section
from tests.assemblies import box, labelled
from tests.cli_run import run_cli


def _peg(depth: float):
    """A 16 x 16 peg `depth` deep in a blind hole of a 40 x 40 x 30 block."""
    block = box((-20, -20, 0), (20, 20, 30)) - box((-8, -8, 30 - depth), (8, 8, 30))
    peg = box((-8, -8, 30 - depth), (8, 8, 40))
    return labelled([peg, block], ["peg", "block"]), np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])


def test_ranking_prefers_the_higher_sliding_share():
    deep, shallow = (holding_section(core.verify(*_peg(d))) for d in (15.0, 4.0))
    # hand-computed: walls 4 x 16 x depth slide, the 16 x 16 floor separates
    assert deep["sliding_share"] == pytest.approx(960 / (960 + 256))
    assert shallow["sliding_share"] == pytest.approx(256 / (256 + 256))
    assert holding_key(deep) < holding_key(shallow)
    assert sorted([shallow, deep], key=holding_key)[0] is deep
    # equal shares (within SHARE_STEP): the wider smallest section first; no share ranks last
    wide = {"sliding_share": 0.503, "min_section_width": 12.0}
    narrow = {"sliding_share": 0.499, "min_section_width": 4.0}
    none = {"sliding_share": None, "min_section_width": None}
    assert sorted([narrow, none, wide], key=holding_key) == [wide, narrow, none]


def _face_area(shape) -> float:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props)
    return props.Mass()


def _sliding_area_by_faces(parts, directions, tol: float = 1e-6) -> dict[tuple[int, int], tuple[float, float]]:
    """Independent of the verifier: per part pair, (sliding, all) area of coplanar, opposite planar faces'
    common regions (OCCT Common of the two faces); sliding when the normal is perpendicular to the
    pair's relative motion d_i - d_j."""
    out: dict[tuple[int, int], tuple[float, float]] = {}
    planes = []
    for p in parts:
        faces = []
        for f in p.faces():
            if f.geom_type != bd.GeomType.PLANE:
                continue
            n = np.array(tuple(f.normal_at()))
            faces.append((f, n, float(n @ np.array(tuple(f.center())))))
        planes.append(faces)
    scale = max(p.bounding_box().diagonal for p in parts)
    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            rel = directions[i] - directions[j]
            rel = rel / np.linalg.norm(rel)
            slide = total = 0.0
            for fa, na, oa in planes[i]:
                for fb, nb, ob in planes[j]:
                    if na @ nb > -1 + tol or abs(oa + ob) > tol * scale:
                        continue
                    common = BRepAlgoAPI_Common(fa.wrapped, fb.wrapped).Shape()
                    area = _face_area(common)
                    total += area
                    if abs(na @ rel) < 1e-6:
                        slide += area
            if total > 0:
                out[(i + 1, j + 1)] = (slide, total)
    return out


def test_design_reports_the_sliding_share_measured_on_its_faces(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "design", "sphere", "--preset", "tetra4", "--out", str(tmp_path / "s"), "--json")
    assert rc == 0, err
    summary = json.loads(out)
    record = json.loads((tmp_path / "s" / "design.json").read_text())
    hold = record["holding"]
    assert summary["holding"] == hold
    step = bd.import_step(str(tmp_path / "s" / "assembly.step"))
    parts = sorted(step.solids(), key=lambda s: -s.volume)  # order does not matter: matched by volume
    vols = [p["volume"] for p in record["parts"]]
    parts = [min(parts, key=lambda s, v=v: abs(s.volume - v)) for v in vols]
    measured = _sliding_area_by_faces(parts, np.array(record["directions"], float))
    by_pair = {tuple(m["parts"]): m for m in hold["interfaces"]}
    assert set(by_pair) == set(measured)
    for key, (slide, total) in measured.items():
        assert by_pair[key]["sliding_area"] == pytest.approx(slide, rel=1e-3), key
        assert by_pair[key]["sliding_share"] == pytest.approx(slide / total, rel=1e-3), key
    assert hold["sliding_share"] == pytest.approx(
        sum(s for s, _ in measured.values()) / sum(t for _, t in measured.values()), rel=1e-3
    )
    # the chosen design is the most face-holding of the valid candidates the pipeline built
    shares = [t["sliding_share"] for t in record["candidates_tried"] if t["result"] == "valid"]
    assert hold["sliding_share"] == pytest.approx(max(shares))
    rc, out, err = run_cli(capsys, "design", "sphere", "--preset", "tetra4", "--out", str(tmp_path / "h"))
    assert rc == 0 and "holding: " in out and "parts 1-2:" in out
