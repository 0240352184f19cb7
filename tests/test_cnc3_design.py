"""cnc3 designs end to end: a small joint designed for a 3 mm radius end mill with 0.2 mm clearance, checked by the
independent checker on the exported parts, the gap measured around the rounds, the CAM frames, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import build123d as bd
import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.GeomAbs import GeomAbs_Cylinder

from core.cli import main
from tests.cli_run import run_cli as _run
from core.process import make_process

# joint_corner3's 30 mm beams leave no room for teeth whose walls keep 2R of plane at R = 3 (4R - C = 11.8 mm):
# that radius is refused, naming R_FIT, at which the design is made (docs/design.md section 6.1)
R_FIT, C = 1.4, 0.2
R = R_FIT
CORNER3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """`coordasm design joint_corner3 --process cnc3 --tool-radius 3 --clearance 0.2 --json`."""
    import contextlib
    import io

    root = tmp_path_factory.mktemp("cnc3")
    dirs = root / "d.json"
    dirs.write_text(json.dumps({"directions": CORNER3}))
    out = root / "out"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(
            [
                "design",
                "joint_corner3",
                "--directions",
                str(dirs),
                "--process",
                "cnc3",
                "--tool-radius",
                str(R),
                "--clearance",
                str(C),
                "--out",
                str(out),
                "--json",
            ]
        )
    assert rc == 0
    return out, json.loads(buf.getvalue())


def _parts(path: Path) -> list[bd.Solid]:
    return list(bd.import_step(str(path)).solids())


def test_cnc3_design_is_cuttable_and_recorded(designed):
    from core.fabrication.cnc3 import check_assembly
    from core.shapes import builtin_shape

    out, summary = designed
    assert summary["valid"] and summary["machining"]["ok"]
    record = json.loads((out / "design.json").read_text())
    assert record["inputs"]["process"]["name"] == "cnc3"
    # the --json machining summary names the tool and each part's CAM STEP, as design.json does
    for brief, p in zip(summary["machining"]["parts"], record["parts"]):
        assert brief["tool_radius"] == R and brief["step"] == p["machining"]["step"]
        assert (out / brief["step"]).is_file() and brief["setups"] == p["machining"]["setups"]
    parts = _parts(out / "assembly.step")
    setups = []
    t = np.array(CORNER3)
    for i, p in enumerate(record["parts"]):
        m = p["machining"]
        assert m["tool_radius"] == R and m["dogbones"] == []
        assert len(m["setups"]) == len(m["cut_area_per_setup"]) == len(m["bed_area_per_setup"]) <= 3
        assert summary["machining"]["parts"][i]["bed_area_per_setup"] == m["bed_area_per_setup"]
        # by hand: part i's setups are its outward normals (t_k - t_i) / sqrt(2) on the two interfaces
        want = {tuple(np.round((t[k] - t[i]) / math.sqrt(2), 9)) for k in range(3) if k != i}
        assert {tuple(np.round(d, 9)) for d in m["setups"]} == want
        assert min(m["cut_area_per_setup"]) > 0
        setups.append(m["setups"])
    # the independent checker, on the parts read back from the exported STEP
    report = check_assembly(parts, builtin_shape("joint_corner3"), setups, R, clearance=C)
    assert report.ok, [p.problems for p in report.parts]
    # no dogbone is needed: every concave corner along a tool axis is a pocket round with a rounded mate
    from core.fabrication.corner_mates import survey_corners

    corners = survey_corners(parts, builtin_shape("joint_corner3"), setups, R, C)
    assert corners.rounds > 0 and corners.mated == corners.rounds, corners
    assert corners.unmated == [] and corners.sharp == []
    # the nominal parts tile the shape exactly: the rounds remove nothing, the gaps are the clearance's
    vol = record["machining"]["volumes"]
    assert abs(vol["removed_by_rounds_and_dogbones"]) <= 1e-6 * vol["shape"]
    assert vol["clearance_gaps"] > 0
    assert abs(sum(p.volume for p in parts) - vol["final_parts"]) <= 1e-6 * vol["shape"]


def test_summary_shows_tiling_noise_as_zero():
    """The nominal parts of a cone design tile the shape exactly: a -4.66e-10 mm^3 difference is rounding, and
    the summary says 0; a real dogbone volume is shown as it is."""
    from core.process.cnc3 import Machining, format_machining

    vol = {"shape": 1e6, "nominal_parts": 1e6, "final_parts": 999e3, "clearance_gaps": 1e3}

    def line(removed: float) -> str:
        return format_machining(Machining(True, "ok", volumes={**vol, "removed_by_rounds_and_dogbones": removed}))[-1]

    assert "rounds and dogbones 0 mm^3, clearance gaps 1000 mm^3" in line(-4.66e-10)
    assert "rounds and dogbones 4.58e+03 mm^3" in line(4579.0)


def test_summary_says_where_the_dogbones_are():
    """The CLI summary gives, under each part with dogbones, one line: per mate the count and the edge they
    run along (its fixed coordinates, the span of the varying one), the axis once (hand-made records)."""
    from core.process.cnc3 import Machining, format_machining

    def bone(edge, corner, axis=(1.0, 0.0, 0.0)):
        return {"edge": edge, "corner_mm": corner, "axis": list(axis), "radius_mm": 3.0}

    bones = [bone([1, 2], [-0.0, y, 400.0]) for y in (37.37, 74.74, 262.63)]
    bones += [bone([3, 1], [0.0, 300.0, z]) for z in (32.87, 367.13)]
    part = {"part": 1, "setups": [[1.0, 0.0, 0.0]], "cut_area_per_setup": [100.0], "dogbones": bones}
    plain = {"part": 2, "setups": [[0.0, 0.0, 1.0]], "cut_area_per_setup": [50.0], "dogbones": []}
    lines = format_machining(Machining(True, "ok", per_part=[part, plain]))
    assert lines[1] == "  part 1: 1 setup(s): [1.000, 0.000, 0.000] 100 mm^2"
    assert lines[2] == (
        "    dogbones 5: 3 at the edge with part 2 (x 0, z 400, y 37.4 .. 262.6), "
        "2 at the edge with part 3 (x 0, y 300, z 32.9 .. 367.1); axis [1, 0, 0]"
    )
    assert lines[3].startswith("  part 2: 1 setup(s)")  # no dogbone line for a part without
    bones[0]["axis"] = [0.0, -1.0, -0.0]
    line = format_machining(Machining(True, "ok", per_part=[part]))[2]
    assert "1 at the edge with part 2 (x 0, y 37.4, z 400, axis [0, -1, 0])" in line and not line.endswith("]")


def test_a_tool_too_large_for_the_beams_is_refused_naming_the_radius_that_fits(capsys, tmp_path):
    """At R = 3 the widest teeth the kinematic stage finds on corner3's 30 mm beams (7.69 mm) keep 1.89 mm of
    plane between their corner rounds: one line, exit 2, nothing written, and the radius the fixture uses."""
    dirs = tmp_path / "d.json"
    dirs.write_text(json.dumps({"directions": CORNER3}))
    argv = ["design", "joint_corner3", "--directions", str(dirs), "--process", "cnc3", "--tool-radius", "3"]
    rc, out, err = _run(capsys, *argv, "--clearance", str(C), "--out", str(tmp_path / "out"))
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "too large for this shape's teeth" in err and "1.89 mm of planar contact" in err, err
    assert f"--tool-radius {R_FIT:.1f} or less" in err and not (tmp_path / "out").exists()


def test_contact_regions_are_2r_wide_by_the_caliper(designed):
    """Issue 10 item 7 on the exported parts, by test_post2_teeth's raster caliper (mesh sections, largest
    disc of each contact region; no design or holding code): every planar contact region is >= 2R wide,
    and the design's own holding measure says the same."""
    from tests.test_post2_teeth import EPS, STEP, contact_widths

    out, _ = designed
    parts = _parts(out / "assembly.step")
    found = [w for i in range(3) for j in range(i + 1, 3) for w, _ in contact_widths(parts[i], parts[j], C)]
    assert len(found) >= 3 * 5  # per pair the cone face, a cap and the tooth's walls
    # the sections EPS off a wall's plane also cut the first sqrt(2 (R - C) EPS) of the tooth's corner rounds
    # on both sides: a wall strip between rounds reads that much wider (main's R = 3 design: 1.89 read 2.56)
    rounds = 2 * math.sqrt(2 * (R - C) * EPS)
    assert min(found) >= 2 * R + rounds - 2 * STEP, sorted(found)[:4]
    record = json.loads((out / "design.json").read_text())
    assert record["holding"]["min_section_width"] >= 2 * R - 1e-6


def test_every_tooth_is_2r_wide_on_the_brep(designed):
    """Issue 10's "every tooth is at least 2R wide", on the exported parts with test_tooth_width's rays
    across back-to-back walls (no design code)."""
    from tests.test_tooth_width import tooth_widths

    out, _ = designed
    parts = _parts(out / "assembly.step")
    t = np.array(CORNER3)
    widths = [
        w
        for i, p in enumerate(parts)
        for k in range(3)
        if k != i
        for w in tooth_widths(p, (t[k] - t[i]) / math.sqrt(2))
    ]
    assert len(widths) > 20
    assert min(widths) >= 2 * R - 1e-3, min(widths)


def _cylinders(part: bd.Solid) -> list[tuple[bd.Face, float, np.ndarray, np.ndarray]]:
    out = []
    for f in part.faces():
        ad = BRepAdaptor_Surface(f.wrapped)
        if ad.GetType() == GeomAbs_Cylinder:
            cyl = ad.Cylinder()
            a, o = cyl.Axis().Direction(), cyl.Axis().Location()
            out.append((f, cyl.Radius(), np.array([a.X(), a.Y(), a.Z()]), np.array([o.X(), o.Y(), o.Z()])))
    return out


def test_gap_around_the_rounds_is_the_clearance(designed):
    """Every tooth round (radius R - C) faces a coaxial pocket round (radius R) of another part; the
    distance between the two faces, by BRepExtrema, is C."""
    out, _ = designed
    parts = _parts(out / "assembly.step")
    cyl = [_cylinders(p) for p in parts]
    radii = sorted({round(r, 6) for cs in cyl for _, r, _, _ in cs})
    assert radii == [round(R - C, 6), round(R, 6)]
    pairs = 0
    for i, cs in enumerate(cyl):
        for f, r, a, o in cs:
            if abs(r - (R - C)) > 1e-6:
                continue
            mates = [
                (g, q)
                for q, ds in enumerate(cyl)
                if q != i
                for g, s, b, p in ds
                if abs(s - R) < 1e-6 and abs(abs(a @ b) - 1) < 1e-9 and np.linalg.norm(np.cross(p - o, a)) < 1e-6
            ]
            assert len(mates) == 1, f"tooth round of part {i + 1} has {len(mates)} coaxial pocket rounds"
            ext = BRepExtrema_DistShapeShape(f.wrapped, mates[0][0].wrapped)
            ext.Perform()
            assert ext.IsDone()
            assert abs(ext.Value() - C) < 1e-6
            pairs += 1
    assert pairs >= 4 * 3  # 4 rounds per tooth, at least one tooth per pair


def test_cam_step_is_in_the_first_setup_frame(designed):
    """DIR/cnc/part_N.step = the part rotated so its first setup is +Z, its lowest point at z = 0."""
    out, _ = designed
    record = json.loads((out / "design.json").read_text())
    parts = _parts(out / "assembly.step")
    for p, rec in zip(parts, record["parts"]):
        m = rec["machining"]
        cam = _parts(out / m["step"])
        assert len(cam) == 1
        rot = np.array([m["frame"]["x"], m["frame"]["y"], m["frame"]["z"]])
        assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-12)
        assert np.allclose(rot[2], m["setups"][0], atol=1e-12) and np.linalg.det(rot) > 0
        # the first setup's direction maps to +Z
        assert np.allclose(rot @ np.array(m["setups"][0]), [0, 0, 1], atol=1e-12)
        bb = cam[0].bounding_box()
        assert abs(bb.min.Z) < 1e-6 and abs(bb.min.X) < 1e-6 and abs(bb.min.Y) < 1e-6
        assert abs(cam[0].volume - p.volume) < 1e-6 * p.volume
        # every model vertex, moved by the recorded frame, is a vertex of the CAM part
        model_v = np.array([tuple(v) for v in p.vertices()])
        cam_v = np.array([tuple(v) for v in cam[0].vertices()])
        moved = (model_v - np.array(m["frame"]["origin"])) @ rot.T
        dist = np.min(np.linalg.norm(moved[:, None, :] - cam_v[None, :, :], axis=2), axis=1)
        assert dist.max() < 1e-6


def test_too_few_setups_is_refused_naming_the_part(capsys, tmp_path):
    """Every corner3 part has two interface normals: one setup cannot cut it (exit 1, nothing written)."""
    dirs = tmp_path / "d.json"
    dirs.write_text(json.dumps({"directions": CORNER3}))
    rc, out, err = _run(
        capsys,
        "design",
        "joint_corner3",
        "--directions",
        str(dirs),
        "--process",
        "cnc3",
        "--tool-radius",
        str(R),
        "--max-setups",
        "1",
        "--out",
        str(tmp_path / "out"),
    )
    assert rc == 1
    assert "part 1 has 2 distinct interface normals" in err and "--max-setups 1" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--process", "cnc3", "--tool-radius", "0"], "--tool-radius must be a finite length > 0"),
        (["--process", "cnc3", "--tool-radius", "-2"], "--tool-radius must be a finite length > 0"),
        (["--process", "cnc3", "--tool-radius", "nan"], "--tool-radius must be a finite length > 0"),
        (["--process", "cnc3"], "needs --tool-radius"),
        (
            ["--process", "cnc3", "--tool-radius", "3", "--max-setups", "0"],
            "--max-setups must be a whole number from 1",
        ),
        (
            ["--process", "cnc3", "--tool-radius", "3", "--max-setups", "7"],
            "--max-setups must be a whole number from 1",
        ),
        (["--process", "cnc3", "--tool-radius", "3", "--fillet", "1"], "--fillet cannot be used with --process cnc3"),
        (["--process", "cnc3", "--tool-radius", "0.2", "--clearance", "0.2"], "must be smaller than --tool-radius"),
        (["--process", "cnc5", "--tool-radius", "3"], "--process 'cnc5' is unknown"),
        (["--tool-radius", "3"], "need --process cnc3"),
        (["--process", "cnc3", "--tool-radius", "1e9"], "too large for the shape: a tooth needs 2R + C = 2e+09 mm"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, argv, match):
    out_dir = tmp_path / "out"
    rc, out, err = _run(capsys, "design", "joint_corner3", "--parts", "3", *argv, "--out", str(out_dir))
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], err
    assert "Traceback" not in err and not out_dir.exists()


def test_process_bounds_by_hand():
    R = 3.0
    p = make_process("cnc3", R, None, C)
    assert p.max_setups == 3
    assert p.min_tooth_width == pytest.approx(6.2) and p.min_tooth_spacing == pytest.approx(6.0)
    # a side wall of a 4R - C tooth: (11.8 - C) less two corner rounds of R - C is 2R of plane
    assert p.min_wall_tooth_width == pytest.approx(11.8) and make_process().min_wall_tooth_width == 0.0
    assert (p.min_wall_tooth_width - C) - 2 * (R - C) == pytest.approx(2 * R)
    # pocket corner r0 + C/2 = R, tooth corner r0 - C/2 = R - C
    assert p.tooth_corner + C / 2 == pytest.approx(R) and p.tooth_corner - C / 2 == pytest.approx(R - C)
    assert make_process().min_feature == 0.0 and make_process().tooth_corner == 0.0


def test_tool_larger_than_a_member_section_exits_2(capsys, tmp_path):
    """joint_l's rails are 60 mm square: a 40 mm radius tool (80 mm wide) cannot cut them."""
    out_dir = tmp_path / "out"
    rc, out, err = _run(capsys, "design", "joint_l", "--process", "cnc3", "--tool-radius", "40", "--out", str(out_dir))
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--tool-radius 40 mm is too large for member 1" in lines[0], err
    assert not out_dir.exists()


def test_a_tool_no_tooth_fits_is_named_in_the_failure(capsys, tmp_path):
    """A 29 mm tool fits joint_l's 60 mm rails (2R < 60) but no tooth 2R + C = 58.2 mm wide fits their
    interface: the line names the tool and its tooth width, not only directions and teeth per pair."""
    out_dir = tmp_path / "out"
    argv = ("design", "joint_l", "--process", "cnc3", "--tool-radius", "29", "--clearance", "0.2")
    rc, out, err = _run(capsys, *argv, "--out", str(out_dir))
    assert rc == 1 and len(err.strip().splitlines()) == 1, (out, err)
    assert "no buildable tooth fits between parts 1-2" in err, err
    assert "a smaller --tool-radius (cnc3 teeth are at least 2R + C = 58.2 mm wide)" in err, err
    assert not out_dir.exists()
