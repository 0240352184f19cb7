"""Issue 15 item 2 and issue 10 item 7 for the flat cross: cnc3 cuttability with R = 3 mm and C = 0.2 mm, on
four small rails (40 mm section, 60 mm from the centre) given as one STEP file per member.  The exported
parts are judged by the independent checker (core.fabrication.cnc3) in the setups the design wrote, by
Algorithm 1 on the final B-rep, the gaps are measured here with BRepExtrema, round against round too
(every concave round R + C/2 has its convex mate R - C/2 at exactly C), and the sliding share is measured
from the B-rep faces (OCCT Common of facing planar faces), not from the design's contact regions.  No tooth
and no cut face is narrower than 2R (issue 10 items 1 and 7), measured on the exported parts by rays along
the faces' inward normals and by each face's extent in every direction, not by the design's numbers."""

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
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.GProp import GProp_GProps
from OCP.gp import gp_Dir, gp_Lin, gp_Pnt
from OCP.IntCurvesFace import IntCurvesFace_ShapeIntersector
from OCP.TopAbs import TopAbs_OUT

import core
from core.cli import main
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


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """(out dir, design.json, the four rails read back from assembly.step, the input shape): one cnc3 design."""
    tmp = tmp_path_factory.mktemp("cross")
    out = tmp / "out"
    args = ["design", *_rail_files(tmp), "--out", str(out), "--process", "cnc3", "--tool-radius", str(R)]
    assert main([*args, "--clearance", str(C), "--json"]) == 0
    record = json.loads((out / "design.json").read_text())
    solids = bd.import_step(str(out / "assembly.step")).solids()
    # each rail is the part reaching furthest along its direction
    parts = [max(solids, key=lambda s: float(np.dot(tuple(s.center()), t))) for t in RAIL_DIRS]
    assert len({id(p) for p in parts}) == 4
    rails = [_level_beam(a, LENGTH, 0.0, SECTION) for a in (0.0, 90.0, 180.0, 270.0)]
    return out, record, parts, rails[0].fuse(*rails[1:]).clean()


def test_flat_cross_in_cnc3_is_cuttable_verified_and_gapped(designed):
    from core.fabrication.cnc3 import check_assembly

    out, record, parts, shape = designed
    assert record["valid"] and record["kinematic"]["partition"] == "flat cross"
    assert record["machining"]["ok"] and all(p["machining"]["check_ok"] for p in record["parts"])
    setups = [p["machining"]["setups"] for p in record["parts"]]
    assert all(len(s) == 3 for s in setups)
    assert len(list((out / "cnc").glob("*.step"))) == 4
    # the rounds are exact mates at C = 0: the nominal parts tile, and no volume goes to rounds or dogbones
    assert record["tiling_nominal"]["ok"]
    assert abs(record["machining"]["volumes"]["removed_by_rounds_and_dogbones"]) < 1e-3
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


def _plane_frame(n: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the plane normal to n (rows)."""
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    return np.array([a, np.cross(n, a)])


def _face_width(face, n: np.ndarray) -> float:
    """The face's narrowest extent (mm): its boundary sampled, projected on every direction of its plane
    (quarter degree steps), the smallest spread."""
    pts = np.array([tuple(e.position_at(t)) for e in face.edges() for t in np.linspace(0.0, 1.0, 9)])
    uv = pts @ _plane_frame(n).T
    angles = np.radians(np.arange(0.0, 180.0, 0.25))
    return float(np.min(np.ptp(uv @ np.array([np.cos(angles), np.sin(angles)]), axis=0)))


def _interior_points(face, spacing: float):
    """Points inside the face: a barycentric grid about `spacing` mm apart in each triangle of its mesh."""
    verts, tris = face.tessellate(0.1)
    corners = np.array([tuple(v) for v in verts])
    for tri in tris:
        a, b, c = corners[list(tri)]
        m = max(1, int(np.ceil(max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b)) / spacing)))
        for i in range(1, m + 1):
            for j in range(1, m + 2 - i):
                k = m + 2 - i - j
                yield (i * a + j * b + k * c) / (i + j + k)


def _material_widths(part, face, n: np.ndarray) -> list[float]:
    """The part's material (mm) behind the face at its interior points: along the inward normal to where the
    line leaves the part (OCCT line-face intersections)."""
    hits = IntCurvesFace_ShapeIntersector()
    hits.Load(part.wrapped, 1e-7)
    out = []
    for p in _interior_points(face, 3.0):
        hits.Perform(gp_Lin(gp_Pnt(*p), gp_Dir(*(-n))), 1e-6, 1e9)
        ts = [hits.WParameter(i) for i in range(1, hits.NbPnt() + 1)]
        out.append(min(t for t in ts if t > 1e-4))
    return out


def test_no_tooth_and_no_cut_face_is_narrower_than_2r(designed):
    """Issue 10 items 1 and 7 on the exported rails: every planar cut face (the input's material goes on just
    outside it) is at least 2R across in every direction (no run-out slivers where the clearance slots leave
    the inner corners), and behind every point of it the rail has at least 2R of material (no thin tooth)."""
    _, record, parts, shape = designed
    faces, widths = 0, []
    for part in parts:
        for f in part.faces():
            if f.geom_type != bd.GeomType.PLANE:
                continue
            n = np.array(tuple(f.normal_at(f.center())))
            beyond = BRepClass3d_SolidClassifier(shape.wrapped, gp_Pnt(*(np.array(tuple(f.center())) + 1e-3 * n)), 1e-7)
            if beyond.State() == TopAbs_OUT:  # on the input's own surface: not cut
                continue
            faces += 1
            assert _face_width(f, n) >= 2 * R, (tuple(f.center()), f.area)
            widths += _material_widths(part, f, n)
    assert faces >= 40 and len(widths) > 1000
    assert min(widths) >= 2 * R
    # the design's own measure (its narrowest contact region) agrees within C: on these small rails it is a
    # corner block's top (>= 2R, above) where the lap above it ends C/2 short of the rail's end
    assert record["holding"]["min_section_width"] >= 2 * R - C


def test_tool_too_large_for_the_rails_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "x"
    rc, _, err = _run(
        capsys, "design", *_rail_files(tmp_path), "--out", str(out), "--process", "cnc3", "--tool-radius", "5"
    )
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "flat cross" in err and "--tool-radius" in err and "Traceback" not in err
    assert not out.exists()
