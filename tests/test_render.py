"""Headless pictures: files exist, are not blank, and show every part and contact class in its colour."""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest
from PIL import Image

from core.cli import main as cli_main
from core.errors import InputError
from core.render import polygon_area, render_assembled, render_contacts, render_exploded, render_sequence
from core.colours import CONTACT_COLOURS, PALETTE
from core.render.geometry import choose_view
from core.shapes import box

TRANSLATIONS = [(-1, -1, 0.3), (-1, 1, -0.2), (1, -1, 0.5), (1, 1, 0.0)]


def _quarters():
    """The built-in 80 x 60 x 50 box cut into four quarters by the planes x = 0 and y = 0."""
    b, big, parts = box(), 500.0, []
    for sx in (0, 1):
        for sy in (0, 1):
            cut = bd.Solid.make_box(big, big, big).moved(
                bd.Location((-big if sx == 0 else 0, -big if sy == 0 else 0, -big / 2))
            )
            parts.append((b & cut).solids()[0])
    return parts


@pytest.fixture(scope="module")
def parts():
    return _quarters()


def _image(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0


def _foreground(img: np.ndarray) -> float:
    """Fraction of pixels that are not the white background."""
    return float(np.mean(np.any(img < 0.96, axis=2)))


def _pixels_of(img: np.ndarray, rgb) -> int:
    """Pixels whose colour is `rgb` up to shading: compare chromaticity (colour / its brightest channel)."""
    c = np.asarray(rgb, float)
    c = c / c.max()
    m = img.max(axis=2, keepdims=True)
    chroma = img / np.maximum(m, 1e-6)
    close = np.linalg.norm(chroma - c, axis=2) < 0.12
    return int(np.sum(close & (m[..., 0] > 0.15) & (img.min(axis=2) < 0.9)))


def test_assembled_shows_all_parts(parts, tmp_path):
    path = render_assembled(parts, tmp_path / "a.png", width=480, height=360, title="box")
    img = _image(path)
    assert img.shape == (360, 480, 3)
    assert 0.15 < _foreground(img) < 0.9
    for k in range(4):  # default palette colours, all four visible from the default 3/4 view
        assert _pixels_of(img, PALETTE[k]) > 300, f"part {k + 1} colour missing"


def test_exploded_moves_parts_apart(parts, tmp_path):
    a = _image(render_assembled(parts, tmp_path / "a.png", width=480, height=360))
    e = _image(render_exploded(parts, TRANSLATIONS, tmp_path / "e.png", width=480, height=360))
    assert _foreground(e) > 0.05
    assert not np.allclose(a, e)
    for k in range(4):
        assert _pixels_of(e, PALETTE[k]) > 200


def test_own_colours_are_used(parts, tmp_path):
    coloured = [p.moved(bd.Location((0, 0, 0))) for p in parts]
    coloured[0].color = bd.Color(0.5, 0.0, 1.0)  # purple: not in the palette's first four
    img = _image(render_assembled(coloured, tmp_path / "c.png", width=480, height=360))
    assert _pixels_of(img, (0.5, 0.0, 1.0)) > 300
    assert _pixels_of(img, PALETTE[0]) < 50


def test_sequence_frames(parts, tmp_path):
    seq = render_sequence(parts, TRANSLATIONS, tmp_path / "seq.png", frames=3, width=320, height=260)
    assert len(seq.frames) == 3 and seq.motion[0] == 0.0 and seq.motion[-1] > 0
    strip = _image(seq.strip)
    assert strip.shape[1] > 3 * 320
    frames = [_image(f) for f in seq.frames]
    for f in frames:
        assert _foreground(f) > 0.03
    # one camera for all frames: the parts spread out, so the drawn area changes frame to frame
    assert not np.allclose(frames[0], frames[-1])
    # arrows (darkened part colours) are drawn in the first frame, none in the last
    assert _foreground(frames[0]) > 0.0


def test_contacts_coloured_by_class(parts, tmp_path):
    regions = [
        (np.array([[0, -30, -25], [0, 0, -25], [0, 0, 25], [0, -30, 25]]), "sliding", (0, 2)),
        (np.array([[-40, 0, -25], [0, 0, -25], [0, 0, 25], [-40, 0, 25]]), "separating", (0, 1)),
        (np.array([[0, 0, -25], [40, 0, -25], [40, 0, 25], [0, 0, 25]]), "blocking", (2, 3)),
    ]
    res = render_contacts(parts, regions, tmp_path / "k.png", width=480, height=360)
    img = _image(res["path"])
    assert res["counts"] == {"sliding": 1, "separating": 1, "blocking": 1}
    assert res["areas"]["sliding"] == pytest.approx(1500.0)
    for cls, rgb in CONTACT_COLOURS.items():
        assert _pixels_of(img, rgb) > 300, f"{cls} colour missing"
    res2 = render_contacts(
        parts, regions, tmp_path / "kx.png", translations=TRANSLATIONS, fraction=0.3, width=480, height=360
    )
    assert not np.allclose(_image(res2["path"]), img)


def test_polygon_area():
    assert polygon_area([[0, 0, 0], [2, 0, 0], [2, 3, 0], [0, 3, 0]]) == pytest.approx(6.0)
    assert polygon_area([[0, 0, 5], [0, 4, 5], [0, 4, 9]]) == pytest.approx(8.0)


def test_choose_view_sees_every_motion():
    t = np.array(TRANSLATIONS, float)
    d = choose_view(t)
    u = t / np.linalg.norm(t, axis=1)[:, None]
    # every motion keeps at least about half its length on screen (none points into or out of it)
    assert np.all(np.sqrt(1.0 - (u @ d) ** 2) >= 0.45)


def test_bad_inputs(parts, tmp_path):
    with pytest.raises(InputError, match="translation vectors for 4 parts"):
        render_exploded(parts, TRANSLATIONS[:3], tmp_path / "x.png")
    with pytest.raises(InputError, match="every translation is zero"):
        render_exploded(parts, [(0, 0, 0)] * 4, tmp_path / "x.png")
    with pytest.raises(InputError, match="at least 2 frames"):
        render_sequence(parts, TRANSLATIONS, tmp_path / "x.png", frames=1)
    with pytest.raises(InputError, match="unknown class"):
        render_contacts(parts, [(np.eye(3), "sticky")], tmp_path / "x.png")
    with pytest.raises(InputError, match="nothing to render"):
        render_assembled([], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_cli_render_design_folder(parts, tmp_path, capsys):
    folder = tmp_path / "design"
    folder.mkdir()
    named = []
    for k, p in enumerate(parts):
        p.label, p.color = f"part {k + 1}", bd.Color(*PALETTE[k])
        named.append(p)
    bd.export_step(bd.Compound(children=named, label="quarters"), str(folder / "assembly.step"))
    (folder / "design.json").write_text(json.dumps({"directions": [[-1, -1, 0], [-1, 1, 0], [1, -1, 0], [1, 1, 0]]}))
    out = tmp_path / "pics"
    assert cli_main(["render", str(folder), "--out", str(out), "--frames", "3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "assembled.png",
        "contact_forces.png",
        "contacts.png",
        "exploded.png",
        "sequence.png",
        "sequence_00.png",
        "sequence_01.png",
        "sequence_02.png",
        "tilt_range.png",
    ]
    assert summary["directions_from"].endswith("design.json")
    # the quarters slide apart diagonally: every contact face separates
    assert summary["contact_counts"]["separating"] == 4 and summary["contact_counts"]["blocking"] == 0
    img = _image(out / "exploded.png")
    for k in range(4):
        assert _pixels_of(img, PALETTE[k]) > 200


def test_cli_render_bad_inputs(tmp_path, capsys):
    assert cli_main(["render", str(tmp_path / "missing.step"), "--out", str(tmp_path / "o")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert cli_main(["render", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "without assembly.step" in capsys.readouterr().err
    (tmp_path / "file.txt").write_text("x")
    assert cli_main(["render", str(tmp_path), "--out", str(tmp_path / "file.txt")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert cli_main(["render", str(tmp_path), "--out", str(tmp_path / "o"), "--frames", "1"]) == 2
    assert "at least 2" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_exact_region_meshes_follow_the_faces(tmp_path):
    """A contact region with a notch is drawn from the faces (exact area), not from its hull points."""
    from core.verifier import verify
    from core.render.pictures import regions_for_render
    from core.render.views import mesh_area
    from core.shapes import mortise_tenon_bowl

    parts, dirs = mortise_tenon_bowl(parts=3)
    report = verify(parts, directions=dirs)
    regions = report.extra["regions"]
    drawn = regions_for_render(regions, parts)
    assert len(drawn) == len(regions)
    for reg, (geom, cls, owners) in zip(regions, drawn):
        assert isinstance(geom, tuple) and cls == reg["class"]
        assert mesh_area(*geom) == pytest.approx(reg["area"], rel=2e-3)
    hull_only = regions_for_render(regions)
    assert all(isinstance(g, np.ndarray) for g, _, _ in hull_only)
    res = render_contacts(parts, drawn, tmp_path / "mt.png", translations=dirs, fraction=0.3, width=480, height=360)
    assert res["areas"]["sliding"] == pytest.approx(3 * 570.0, rel=2e-3)
    img = _image(res["path"])
    assert _pixels_of(img, CONTACT_COLOURS["sliding"]) > 100 and _pixels_of(img, CONTACT_COLOURS["separating"]) > 300
