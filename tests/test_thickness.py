"""The thin-material measure and rule (core.fabrication.thickness), against answers computed by
hand (a plate, a box, a wedge of known angle), against OCCT's exact ray/shape intersection and
point classification, and on the mug whose old design left fins (realize rejects or repairs it,
allow_thin keeps it and says where).  Lengths in mm."""

from __future__ import annotations

import json
import math
from pathlib import Path

import build123d as bd
import numpy as np
import pytest
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.IntCurvesFace import IntCurvesFace_ShapeIntersector
from OCP.TopAbs import TopAbs_IN
from OCP.gp import gp_Dir, gp_Lin, gp_Pnt

from core.errors import InputError
from core.fabrication.thickness import (
    MAX_EXCESS,
    check_min_thickness,
    ray_thickness,
    surface_samples,
    thin_material,
    thin_rule,
)
from core.geometry.tessellation import merged_tessellation

DATA = Path(__file__).parent / "data"


def sigma(p: float, n: int) -> float:
    """Standard error of a sampled share p from n area-weighted samples."""
    return math.sqrt(max(p * (1 - p), 1e-4) / n)


def test_plate_thinner_than_tau_is_all_thin_thicker_is_none():
    """A plate t thick: its two big faces are t thick, its four sides 100 mm; so the thin share is
    the big faces' share of the area when t < tau, and exactly 0 when t > tau."""
    big = bd.Solid.make_box(100, 100, 100)
    rep = thin_material([bd.Solid.make_box(100, 100, 2)], big, tau=3.0, samples=2000)
    expect = 2 * 100 * 100 / (2 * 100 * 100 + 4 * 100 * 2)
    assert rep.parts[0].share == pytest.approx(expect, abs=4 * sigma(expect, 2000))
    assert rep.parts[0].min_thickness == pytest.approx(2.0, abs=1e-9)
    assert rep.input_share == 0.0 and not rep.ok and rep.thin_parts == [1]
    thick = thin_material([bd.Solid.make_box(100, 100, 4)], big, tau=3.0)
    assert thick.parts[0].share == 0.0 and thick.parts[0].min_thickness is None and thick.ok


def test_box_has_no_thin_strips():
    """At a right-angled edge the inward ray runs parallel to the neighbouring face: a box 80 x 60
    x 50 is nowhere thinner than its smallest side, even right beside its edges."""
    box = bd.Solid.make_box(80, 60, 50)
    rep = thin_material([box], box, tau=49.0, samples=4000)
    assert rep.input_share == 0.0 and rep.parts[0].share == 0.0
    rep = thin_material([box], box, tau=55.0, samples=4000)  # now the 50 mm walls count: faces z = 0, 50
    expect = 2 * 80 * 60 / (2 * (80 * 60 + 80 * 50 + 60 * 50))
    assert rep.parts[0].share == pytest.approx(expect, abs=4 * sigma(expect, 4000))


def wedge(alpha_deg: float, length: float, width: float) -> bd.Solid:
    """A prism over the right triangle (0,0), (L,0), (L, L tan a) in xy, `width` long in z."""
    h = length * math.tan(math.radians(alpha_deg))
    face = bd.Face(bd.Wire.make_polygon([(0, 0, 0), (length, 0, 0), (length, h, 0)], close=True))
    return bd.Solid.extrude(face, (0, 0, width))


def wedge_thickness(p: np.ndarray, n: np.ndarray, a: float, length: float, width: float) -> float:
    """Inward-normal thickness of the wedge at surface point p with outward normal n, by hand."""
    ta = math.tan(a)
    if n[2] < -0.5 or n[2] > 0.5:  # end caps
        return width
    if n[1] < -0.5:  # bottom y = 0: up to the slope y = x tan a
        return p[0] * ta
    if n[0] > 0.5:  # the end x = L: back to the slope x = y / tan a
        return length - p[1] / ta
    s = math.hypot(p[0], p[1])  # the slope, s from the apex: to the bottom, or to x = L
    return min(s * ta, (length - s * math.cos(a)) / math.sin(a))


def test_wedge_thickness_and_share_match_the_hand_computation():
    a, length, width, tau = math.radians(30.0), 60.0, 40.0, 3.0
    w = wedge(30.0, length, width)
    v, t, _ = merged_tessellation(w, 0.01)
    pts, nrm, _, _ = surface_samples(v, t, 3000, seed=4)
    d = ray_thickness(pts, nrm, v, t, cap=1000.0)
    want = np.array([wedge_thickness(p, n, a, length, width) for p, n in zip(pts, nrm)])
    assert np.allclose(d, want, atol=1e-6), np.max(np.abs(d - want))
    # thin strips: bottom x < tau / tan a, slope s < tau / tan a, end face's top tau tan a; caps thick
    h = length * math.tan(a)
    thin = width * (2 * tau / math.tan(a) + tau * math.tan(a))
    total = width * (length + length / math.cos(a) + h) + length * h
    rep = thin_material([w], w, tau=tau, samples=4000)
    assert rep.input_share == pytest.approx(thin / total, abs=4 * sigma(thin / total, 4000))
    assert abs(rep.parts[0].excess) <= MAX_EXCESS and rep.ok


def test_ray_measure_agrees_with_occt_on_curved_parts():
    """On the mug (curved walls, a torus handle) the tessellation's thickness matches OCCT's exact
    ray/shape intersection, and every ray segment it measures lies inside the solid."""
    from core.shapes import builtin_shape

    mug = builtin_shape("mug")
    diag = mug.bounding_box().diagonal
    defl = 1e-3 * diag
    v, t, _ = merged_tessellation(mug, defl)
    pts, nrm, _, _ = surface_samples(v, t, 40, seed=1)
    d = ray_thickness(pts, nrm, v, t, cap=diag)
    ix = IntCurvesFace_ShapeIntersector()
    ix.Load(mug.wrapped, 1e-7)
    checked = 0
    for p, n, dm in zip(pts, nrm, d):
        ix.Perform(gp_Lin(gp_Pnt(*p), gp_Dir(*(-n))), 1e-3, 2 * diag)
        # the sample lies on a chord triangle, up to defl off the exact surface it came from
        ts = sorted(w for w in (ix.WParameter(k) for k in range(1, ix.NbPnt() + 1)) if w > 3 * defl)
        assert ts and np.isfinite(dm)
        assert dm == pytest.approx(ts[0], abs=3 * defl), (p, n, dm, ts)
        for f in (0.25, 0.5, 0.75):  # the wall is solid material all the way
            q = p - f * dm * n
            assert BRepClass3d_SolidClassifier(mug.wrapped, gp_Pnt(*q), 1e-7).State() == TopAbs_IN
        checked += 1
    assert checked == 40


def _halves(shape: bd.Solid, z: float) -> list[bd.Solid]:
    """shape cut by the plane z = const into (top, bottom)."""
    big = 1000.0
    top = (shape & bd.Solid.make_box(big, big, big).moved(bd.Location((-big / 2, -big / 2, z)))).solids()[0]
    low = (shape & bd.Solid.make_box(big, big, big).moved(bd.Location((-big / 2, -big / 2, z - big)))).solids()[0]
    return [top, low]


def test_inherited_thinness_is_not_blamed_on_the_cut():
    """A block with a 1 mm fin on top, cut below the fin: the top part holds all of the input's
    thin fin (its share is far above the input's), but every thin sample lies on the input's own
    faces where the input is just as thin: inherited, so the rule holds.  The same block cut 1 mm
    below its top face makes a skin the cut did make: it breaks the rule."""
    block = bd.Solid.make_box(60, 60, 20)
    fin = bd.Solid.make_box(40, 1, 40).moved(bd.Location((10, 29.5, 20)))
    finned = (block + fin).solids()[0]
    parts = _halves(finned, 15.0)
    v, t, _ = merged_tessellation(parts[0], 1e-3 * parts[0].bounding_box().diagonal)
    literal = thin_rule([(v, t, None)], finned, 3.0)  # no attribution: the input's share alone
    assert literal.parts[0].excess > MAX_EXCESS and not literal.ok  # share alone blames the top part
    rep = thin_material(parts, finned, tau=3.0)
    top = rep.parts[0]
    assert top.share > rep.input_share + 0.05 and top.inherited == pytest.approx(top.share, abs=0.01) and rep.ok
    skin = thin_material(_halves(block, 19.0), block, tau=3.0)
    assert skin.parts[0].inherited == 0.0 and skin.parts[0].share > 0.9 and skin.thin_parts == [1]


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), 500.0, "thin"])
def test_min_thickness_validation(bad):
    with pytest.raises(InputError, match="--min-thickness"):
        check_min_thickness(bad, 161.0)
    assert check_min_thickness(2.5, 161.0) == 2.5


def _run(capsys, *argv):
    from core.cli import main

    try:
        rc = main(list(argv))
    except SystemExit as exc:
        rc = exc.code
    return (rc, *capsys.readouterr())


@pytest.mark.parametrize("value", ["0", "-2", "nan", "inf", "1e6"])
def test_cli_min_thickness_exits_2_one_line(capsys, tmp_path, value):
    out = tmp_path / "out"
    rc, _, err = _run(capsys, "design", "mug", "--parts", "4", f"--min-thickness={value}", "--out", str(out))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "--min-thickness" in err, err
    assert not out.exists()


def test_cli_thin_refusal_says_what_to_change(capsys, tmp_path):
    """A design the thin-material rule refuses: the one line starts with the two flags that change that
    (the workbench names its MinThickness / AllowThin the same way); nothing is written."""
    out = tmp_path / "out"
    rc, _, err = _run(capsys, "design", "joint_l", "--min-thickness", "20", "--out", str(out))
    assert rc == 1 and len(err.strip().splitlines()) == 1, err
    assert err.startswith(
        "coordasm design: no valid design, nothing written: the thin-material rule refused the parts: lower "
        "--min-thickness (now 20 mm) or add --allow-thin to write them and see where they are thin; "
    ), err
    assert "thinner than 20 mm" in err and not out.exists()


def mug_model():
    from core.model.interface import InterfaceModel

    return InterfaceModel.from_dict(json.loads((DATA / "mug_sphere4_model.json").read_text()))


def test_pull_back_moves_the_side_facing_the_spot():
    """A tooth 20 x 10 x 8 on the plane z = 0 (owner i: it reaches to -z): a spot beyond its +u
    side moves that side back by tau and keeps the -u side; a spot below its cap makes it tau
    shallower; a tooth that would get narrower than tau is dropped (None)."""
    from core.model.interface import Tooth
    from core.realize.thin_repair import pull_back

    n, tau = np.array([0.0, 0.0, 1.0]), 2.0
    tooth = Tooth([0, 0, 0], [1, 0, 0], 10.0, 5.0, 8.0, owner=0)
    side = pull_back(tooth, n, True, np.array([11.0, 0.0, -4.0]), tau)
    assert side.half_u == pytest.approx(9.0) and side.center[0] == pytest.approx(-1.0)
    assert side.center[0] - side.half_u == pytest.approx(-10.0) and side.depth == 8.0
    cap = pull_back(tooth, n, True, np.array([0.0, 1.0, -9.0]), tau)
    assert cap.depth == pytest.approx(6.0) and cap.half_u == 10.0 and cap.half_v == 5.0
    narrow = Tooth([0, 0, 0], [1, 0, 0], 10.0, 1.5, 8.0, owner=0)
    assert pull_back(narrow, n, True, np.array([0.0, 2.0, -4.0]), tau) is None


def test_mug_old_design_is_thin_and_is_refused_or_repaired():
    """The kinematic stage's 4-part mug (the model the old code built, with fins on the handle
    part): kept as it is (allow_thin, no repairs) it breaks the rule, and the report says where;
    realized by default it is either repaired into parts within the rule or refused."""
    from core.realize import RealizationError, realize
    from core.shapes import builtin_shape

    mug, model = builtin_shape("mug"), mug_model()
    old = realize(mug, model, allow_thin=True, thin_repairs=0, motion_check=False)
    th = old.checks["thickness"]
    assert th["ok"] is False and th["thin_parts"] and th["where"].startswith("part ")
    worst = max(th["parts"], key=lambda p: p["share"])
    assert worst["share"] - th["input_share"] > MAX_EXCESS and worst["spots"]
    json.dumps(th, allow_nan=False)  # JSON-able and finite
    try:
        new = realize(mug, model, motion_check=False, thin_repairs=1)
    except RealizationError as exc:
        assert "thin material" in str(exc) and "part " in str(exc)
        return
    # repaired: an independent sampling (another seed) of the final parts agrees with the rule
    check = thin_material(new.parts, mug, th["tau"], seed=7)
    assert new.checks["thickness"]["ok"] and new.checks["thickness"]["repairs"]
    assert max(p.excess for p in check.parts) <= MAX_EXCESS + 4 * sigma(0.05, 2000)


def test_cli_allow_thin_writes_the_design_and_says_where(capsys, tmp_path):
    """The 4-part bowl: the reference centre sits in the base, and the cone faces leave a flat
    pyramid with wedge edges (part 3).  With --allow-thin it is written, valid, and the summary
    and design.json say which parts are thin, how much, and where."""
    out = tmp_path / "bowl4"
    rc, stdout, err = _run(capsys, "design", "bowl", "--parts", "4", "--allow-thin", "--out", str(out))
    assert rc == 0, err
    line = next(x for x in stdout.splitlines() if x.startswith("thin material"))
    assert "BREAKS the rule, allowed by --allow-thin: part " in line and " near [" in line
    rec = json.loads((out / "design.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    thin = rec["thin_material"]
    assert rec["valid"] is True and rec["inputs"]["allow_thin"] is True and thin["ok"] is False
    assert thin["tau"] == pytest.approx(
        0.02
        * np.linalg.norm(np.subtract(rec["inputs"]["shape_info"]["bbox_max"], rec["inputs"]["shape_info"]["bbox_min"]))
    )
    for p in thin["parts"]:
        # design.md 7: the part's own uncut surface may be thin where the input is (inherited)
        assert p["excess"] == pytest.approx(p["share"] - max(thin["input_share"], p["inherited"]))
    bad = [p for p in thin["parts"] if p["part"] in thin["thin_parts"]]
    assert bad and all(p["excess"] > MAX_EXCESS and p["spots"] and p["min_thickness"] < thin["tau"] for p in bad)
    # the written parts, read back from the STEP and sampled with another seed, break the rule in the same parts
    from core.io.parts import load_parts
    from core.shapes import builtin_shape

    parts = [p.solid for p in load_parts([str(out / "assembly.step")])]
    again = thin_material(parts, builtin_shape("bowl"), thin["tau"], seed=11)
    assert set(again.thin_parts) & set(thin["thin_parts"])
