"""Export: STEP read back (names, colours, volumes, order), IGES, STL, 3MF, exploded STEP, JSON; shape input."""

from __future__ import annotations

import json
import math
import zipfile

import build123d as bd
import numpy as np
import pytest
import trimesh

from core.colours import PALETTE
from core.errors import InputError
from core.io.export import export_assembly, exploded, labelled_parts, write_json, write_step
from core.io.shape_input import load_shape


def _parts():
    """Three solids that touch: a box, a cylinder on top, a wedge-like box beside (mm)."""
    a = bd.Solid.make_box(20, 20, 10)
    b = bd.Solid.make_cylinder(5, 8).moved(bd.Location((10, 10, 10)))
    c = bd.Solid.make_box(10, 20, 10).moved(bd.Location((20, 0, 0)))
    return labelled_parts([a, b, c], ["base", "peg", "side"])


def test_step_round_trip_names_colours_volumes_order(tmp_path):
    parts = _parts()
    path = write_step(parts, tmp_path / "a.step")
    text = path.read_text()
    assert "AUTOMOTIVE_DESIGN" in text  # AP214
    back = bd.import_step(str(path))
    kids = list(back.children)
    assert [k.label for k in kids] == ["base", "peg", "side"]
    for k, p, rgb in zip(kids, parts, PALETTE):
        assert isinstance(k, bd.Solid)
        assert k.volume == pytest.approx(p.volume, rel=1e-6)
        assert np.allclose(tuple(k.color)[:3], rgb, atol=1e-3)
    assert kids[1].volume == pytest.approx(math.pi * 25 * 8, rel=1e-6)


def test_all_formats_written_and_readable(tmp_path):
    parts = _parts()
    dirs = np.array([[0, 0, -1.0], [0, 0, 1.0], [1.0, 0, 0]])
    w = export_assembly(
        parts,
        tmp_path,
        formats=["step", "iges", "stl", "3mf"],
        directions=dirs,
        explode=30.0,
        record={"valid": True, "v": np.arange(3)},
    )
    # IGES: read back with OCCT, same total volume
    from OCP.IGESControl import IGESControl_Reader

    reader = IGESControl_Reader()
    assert reader.ReadFile(w["iges"]) == 1
    reader.TransferRoots()
    iges = bd.Compound(reader.OneShape())
    assert sum(f.area for f in iges.faces()) == pytest.approx(sum(p.area for p in parts), rel=1e-6)
    # STL per part: closed meshes with the part's volume (tessellated cylinder: a little less)
    assert [p.split("/")[-1] for p in w["stl"]] == ["base.stl", "peg.stl", "side.stl"]
    for f, p in zip(w["stl"], parts):
        m = trimesh.load(f, force="mesh")
        assert m.is_watertight
        assert m.volume == pytest.approx(p.volume, rel=2e-3)
    # 3MF: one per part plus the assembly, each a zip with a 3D model inside
    assert len(w["3mf"]) == 4
    for f in w["3mf"]:
        with zipfile.ZipFile(f) as z:
            assert any(n.endswith(".model") for n in z.namelist())
    # exploded: the largest direction moves 30 mm
    ex = bd.import_step(w["exploded_step"])
    moved = [k.bounding_box().min - p.bounding_box().min for k, p in zip(ex.children, parts)]
    assert np.allclose(tuple(moved[0]), (0, 0, -30), atol=1e-6)
    assert np.allclose(tuple(moved[2]), (30, 0, 0), atol=1e-6)
    assert [k.label for k in ex.children] == ["base", "peg", "side"]
    assert json.loads(open(w["design_json"]).read()) == {"valid": True, "v": [0, 1, 2]}


def test_exploded_keeps_magnitudes():
    parts = _parts()
    ex = exploded(parts, [[0, 0, 2.0], [0, 0, 1.0], [0, 0, 0.5]], 10.0)
    dz = [k.bounding_box().min.Z - p.bounding_box().min.Z for k, p in zip(ex, parts)]
    assert np.allclose(dz, [10.0, 5.0, 2.5])


def test_unknown_format_and_nan_json_refused(tmp_path):
    with pytest.raises(InputError, match="unknown export format"):
        export_assembly(_parts(), tmp_path / "x", formats=["step", "dwg"])
    with pytest.raises(ValueError):
        write_json({"x": float("nan")}, tmp_path / "bad.json")


def test_load_shape_step_brep_builtin_and_refusals(tmp_path):
    box = bd.Solid.make_box(10, 20, 30)
    bd.export_step(box, str(tmp_path / "one.step"))
    loaded = load_shape(str(tmp_path / "one.step"))
    s, info = loaded.solid, loaded.info
    assert info["kind"] == "step" and s.volume == pytest.approx(6000, rel=1e-9)
    bd.export_brep(box, str(tmp_path / "one.brep"))
    loaded = load_shape(str(tmp_path / "one.brep"), units="cm")
    s, info = loaded.solid, loaded.info
    assert s.volume == pytest.approx(6000e3, rel=1e-9) and info["scale"] == 10.0
    loaded = load_shape("sphere")
    s, info = loaded.solid, loaded.info
    assert info["kind"] == "builtin" and s.volume == pytest.approx(4 / 3 * math.pi * 50**3, rel=1e-6)
    loaded = load_shape(bd.Solid.make_sphere(3))
    s, info = loaded.solid, loaded.info
    assert info["kind"] == "object"
    two = bd.Compound(children=[box, bd.Solid.make_box(1, 1, 1).moved(bd.Location((50, 0, 0)))])
    bd.export_step(two, str(tmp_path / "two.step"))
    with pytest.raises(InputError, match="contains 2 solids"):
        load_shape(str(tmp_path / "two.step"))
    bd.export_step(bd.Compound(box.faces()[:3]), str(tmp_path / "faces.step"))
    with pytest.raises(InputError, match="contains no solid"):
        load_shape(str(tmp_path / "faces.step"))
    with pytest.raises(InputError, match="neither a shape file nor a built-in"):
        load_shape("dodecahedron")
    (tmp_path / "x.dwg").write_text("x")
    with pytest.raises(InputError, match="unknown shape file type"):
        load_shape(str(tmp_path / "x.dwg"))
    (tmp_path / "bad.step").write_text("not a step file")
    with pytest.raises(InputError, match="STEP"):
        load_shape(str(tmp_path / "bad.step"))


def test_planar_parts_step_without_pcurves_reads_back_whole(tmp_path):
    """Parts made only of planes are written without pcurves (faster, half the file); they read back as
    valid solids of the same volume and faces.  A part with a curved face keeps its pcurves."""
    wedge = bd.extrude(bd.Polygon((0, 0), (20, 0), (0, 15), align=None), 10).solid()
    box = bd.Solid.make_box(20, 20, 10).moved(bd.Location((0, 0, 10)))
    planar = labelled_parts([wedge, box], ["wedge", "box"])
    text = write_step(planar, tmp_path / "p.step").read_text()
    assert "PCURVE" not in text
    kids = list(bd.import_step(str(tmp_path / "p.step")).children)
    for k, p in zip(kids, planar):
        assert k.is_valid
        assert len(k.faces()) == len(p.faces())
        assert k.volume == pytest.approx(p.volume, rel=1e-9)
    assert kids[0].volume == pytest.approx(0.5 * 20 * 15 * 10, rel=1e-9)
    assert "PCURVE" in write_step(_parts(), tmp_path / "c.step").read_text()
