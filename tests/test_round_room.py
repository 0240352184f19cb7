"""r/2 only where a round of r has no room (core/realize/round_room.py, docs/design.md 17.11), against strip
widths and distances computed by hand, and the rounds read back from the filleted B-rep."""

from __future__ import annotations

import math

import build123d as bd
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_Cylinder

from core.realize.attempts import fillet_shape
from core.realize.fillet import fillet_parts
from core.realize.round_room import round_radii, strip_width

from assemblies import box

# a 20 x 20 x 10 block with a 2 mm step 0.6 mm behind its top front edge: that edge's top face is 0.6 mm wide
STEP = box((0, 0, 0), (20, 20, 10)).cut(box((0, 0.6, 8), (20, 20, 10))).solids()[0]


def _edge(shape: bd.Shape, centre) -> int:
    edges = shape.edges()
    return min(range(len(edges)), key=lambda k: (edges[k].center() - bd.Vector(*centre)).length)


TOP_FRONT, BACK_TOP, FRONT_BOTTOM = (_edge(STEP, c) for c in ((10, 0, 10), (10, 20, 8), (10, 0, 0)))


def test_strip_width_is_r_tan_half_the_normals_angle():
    # an equilateral prism: material angle 60 deg, normals 120 deg apart, strip r tan(60 deg) = r sqrt(3)
    tri = bd.Face(bd.Wire.make_polygon([(0, 0, 0), (10, 0, 0), (5, 5 * math.sqrt(3), 0)], close=True))
    prism = bd.Solid.extrude(tri, (0, 0, 20))
    k = _edge(prism, (0, 0, 10))
    faces = [f for f in prism.faces() if any(e.is_same(prism.edges()[k]) for e in f.edges())]
    assert strip_width(prism.edges()[k], faces[0], faces[1], 1.0) == pytest.approx(math.sqrt(3), rel=1e-9)
    box_faces = [f for f in STEP.faces() if any(e.is_same(STEP.edges()[FRONT_BOTTOM]) for e in f.edges())]
    assert strip_width(STEP.edges()[FRONT_BOTTOM], *box_faces, 2.0) == pytest.approx(2.0, rel=1e-9)


def test_r_over_2_only_on_the_edge_whose_strip_reaches_the_step():
    ids = [TOP_FRONT, BACK_TOP, FRONT_BOTTOM]
    assert round_radii(STEP, ids, 1.0) == [0.5, 1.0, 1.0]  # strip 1 mm > 0.6 mm to the step's edge
    assert round_radii(STEP, ids, 0.5) == [0.5, 0.5, 0.5]  # strip 0.5 mm < 0.6 mm: room
    with pytest.raises(RuntimeError):  # why: OCCT cannot round that edge at 1 mm
        fillet_shape(STEP, [TOP_FRONT], 1.0)


def _cylinder_radii(shape: bd.Shape) -> list[float]:
    out = []
    for f in shape.faces():
        surf = BRepAdaptor_Surface(f.wrapped)
        if surf.GetType() == GeomAbs_Cylinder:
            out.append(round(surf.Cylinder().Radius(), 9))
    return sorted(out)


def test_first_attempt_rounds_the_others_at_r():
    ids = [TOP_FRONT, BACK_TOP, FRONT_BOTTOM]
    (out,), (info,) = fillet_parts([STEP], [ids], 1.0, time_limit=20.0, budget=60.0)
    assert [a["status"] for a in info["attempts"]] == ["ok"]
    assert info["attempts"][0]["half_radius_edges"] == [TOP_FRONT]
    assert info["radius"] == 1.0 and info["filleted"] == 3 and info["half_radius_edges"] == [TOP_FRONT]
    assert _cylinder_radii(out) == [0.5, 1.0, 1.0]  # read back from the rounded B-rep
    # each convex round of r on a 90 degree edge removes (1 - pi/4) r^2 per mm of its 20 mm
    removed = 20 * (1 - math.pi / 4) * (0.5**2 + 1.0 + 1.0)
    assert STEP.volume - out.volume == pytest.approx(removed, rel=1e-6)
