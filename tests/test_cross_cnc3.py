"""Issue 15 item 2 and issue 10 item 7 for the flat cross: cnc3 cuttability with R = 3 mm and C = 0.2 mm, on
four small rails (40 mm section, 60 mm from the centre) given as one STEP file per member.  The exported
parts are judged by the independent checker (core.fabrication.cnc3) in the setups the design wrote, by
Algorithm 1 on the final B-rep, the gaps are measured here with BRepExtrema, round against round too
(every concave round R + C/2 has its convex mate R - C/2 at exactly C), and the sliding share is measured
from the B-rep faces (OCCT Common of facing planar faces), not from the design's contact regions."""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepGProp import BRepGProp
from OCP.Extrema import Extrema_ExtFlag_MIN
from OCP.GProp import GProp_GProps

import core
from core.joints.gallery import _level_beam
from tests.cli_run import run_cli as _run

R, C = 3.0, 0.2
SECTION, LENGTH = 40.0, 60.0
RAIL_DIRS = [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]
# the partition before issue 10 item 7 (cycle teeth in a 0.2 H layer and a bar through the node), on these
# rails with the same R and C, measured by _sliding_share: 504 of 4929 mm^2
OLD_SLIDING_SHARE = 0.102


def _rail_files(tmp_path) -> list[str]:
    files = []
    for k, angle in enumerate((0.0, 90.0, 180.0, 270.0)):
        path = tmp_path / f"rail{k + 1}.step"
        bd.export_step(_level_beam(angle, LENGTH, 0.0, SECTION), str(path))
        files.append(str(path))
    return files


def _distance(a, b) -> float:
    """The smallest distance (mm) between two shapes, by BRepExtrema (minima only: faster, the same value)."""
    d = BRepExtrema_DistShapeShape()
    d.LoadS1(a.wrapped)
    d.LoadS2(b.wrapped)
    d.SetFlag(Extrema_ExtFlag_MIN)
    d.Perform()
    assert d.IsDone()
    return d.Value()


def _boxes_within(a, b, margin: float) -> bool:
    """The two shapes' bounding boxes come within margin mm (a cheap screen before BRepExtrema)."""
    ba, bb = a.bounding_box(), b.bounding_box()
    return all(
        lo_a - margin <= hi_b and lo_b - margin <= hi_a
        for lo_a, hi_a, lo_b, hi_b in (
            (ba.min.X, ba.max.X, bb.min.X, bb.max.X),
            (ba.min.Y, ba.max.Y, bb.min.Y, bb.max.Y),
            (ba.min.Z, ba.max.Z, bb.min.Z, bb.max.Z),
        )
    )


def _area(shape) -> float:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props)
    return props.Mass()


def _sliding_share(parts, directions, gap: float) -> float:
    """Sliding area / contact area, from the B-rep: every pair of planar faces of two parts with opposite
    normals whose planes lie `gap` mm apart touch where one, moved across the gap, overlaps the other (OCCT
    Common); the pair slides there when the normal is perpendicular to d_j - d_i."""
    d = np.asarray(directions, dtype=float)
    planes = []
    for k, p in enumerate(parts):
        for f in p.faces():
            if f.geom_type == bd.GeomType.PLANE:
                n = np.array(tuple(f.normal_at(f.center())))
                planes.append((k, f, n, float(n @ np.array(tuple(f.center())))))
    sliding = total = 0.0
    for a, (i, f, n, off) in enumerate(planes):
        for j, g, m, off_g in planes[a + 1 :]:
            if j == i or n @ m > -1 + 1e-9 or abs(-off_g - off - gap) > 1e-6:
                continue
            area = _area(BRepAlgoAPI_Common(f.wrapped, g.moved(bd.Location(tuple(-gap * n))).wrapped).Shape())
            total += area
            sliding += area if abs(n @ (d[j] - d[i])) < 1e-6 else 0.0
    return sliding / total


def _design(tmp, capsys):
    out = tmp / "out"
    args = ["design", *_rail_files(tmp), "--out", str(out), "--process", "cnc3", "--tool-radius", str(R)]
    rc, _, err = _run(capsys, *args, "--clearance", str(C), "--json")
    assert rc == 0, err
    record = json.loads((out / "design.json").read_text())
    solids = bd.import_step(str(out / "assembly.step")).solids()
    # each rail is the part reaching furthest along its direction
    parts = [max(solids, key=lambda s: float(np.dot(tuple(s.center()), t))) for t in RAIL_DIRS]
    assert len({id(p) for p in parts}) == 4
    return out, record, parts


def test_flat_cross_in_cnc3_is_cuttable_verified_and_gapped(tmp_path, capsys):
    from core.fabrication.cnc3 import check_assembly

    out, record, parts = _design(tmp_path, capsys)
    assert record["valid"] and record["kinematic"]["partition"] == "flat cross"
    assert record["machining"]["ok"] and all(p["machining"]["check_ok"] for p in record["parts"])
    setups = [p["machining"]["setups"] for p in record["parts"]]
    assert all(len(s) == 3 for s in setups)
    assert len(list((out / "cnc").glob("*.step"))) == 4
    # the rounds are exact mates at C = 0: the nominal parts tile, and no volume goes to rounds or dogbones
    assert record["tiling_nominal"]["ok"]
    assert abs(record["machining"]["volumes"]["removed_by_rounds_and_dogbones"]) < 1e-3
    rails = [_level_beam(a, LENGTH, 0.0, SECTION) for a in (0.0, 90.0, 180.0, 270.0)]
    shape = rails[0].fuse(*rails[1:]).clean()
    # the independent checker on the parts read back from the STEP, in the setups the design wrote
    rep = check_assembly(parts, shape, setups, R, clearance=C)
    assert rep.ok, [p.problems[:2] for p in rep.parts]
    # Algorithm 1 on the final B-rep (contacts within the gap C)
    ver = core.verify(parts, directions=RAIL_DIRS, gap=C, curved=False)
    assert ver.unique_coordinate_motion and ver.to_dict()["matches_directions"] is True
    # the gaps, measured: C to both neighbours and between both opposite pairs (the laps, the tongues)
    # (the design measured every pair: record["clearance"])
    for k in range(4):
        assert _distance(parts[k], parts[(k + 1) % 4]) == pytest.approx(C, abs=1e-5)
    assert _distance(parts[0], parts[2]) == pytest.approx(C, abs=1e-5)
    assert _distance(parts[1], parts[3]) == pytest.approx(C, abs=1e-5)
    # every concave round R + C/2 faces a convex round R - C/2 of another part exactly C away
    rounds = []
    for k, p in enumerate(parts):
        for f in p.faces():
            if f.geom_type == bd.GeomType.CYLINDER:
                rounds.append((k, BRepAdaptor_Surface(f.wrapped).Cylinder().Radius(), f))
    concave = [(k, f) for k, r, f in rounds if abs(r - (R + C / 2)) < 1e-6]
    convex = [(k, f) for k, r, f in rounds if abs(r - (R - C / 2)) < 1e-6]
    assert len(concave) >= 16 and convex
    for k, f in concave:
        near = [g for m, g in convex if m != k and _boxes_within(f, g, 1.0)]
        assert near and min(_distance(f, g) for g in near) == pytest.approx(C, abs=1e-5)
    # held by faces: the sliding share from the B-rep faces, well above the old partition's, and the
    # design's own measure (its contact regions) agrees
    share = _sliding_share(parts, RAIL_DIRS, C)
    assert share > 4 * OLD_SLIDING_SHARE
    assert record["holding"]["sliding_share"] == pytest.approx(share, abs=0.01)


def test_tool_too_large_for_the_rails_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "x"
    rc, _, err = _run(
        capsys, "design", *_rail_files(tmp_path), "--out", str(out), "--process", "cnc3", "--tool-radius", "5"
    )
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "flat cross" in err and "--tool-radius" in err and "Traceback" not in err
    assert not out.exists()
