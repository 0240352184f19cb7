"""The held node's prisms (docs/design.md 17.6, round 10): the level beams' cone cell as one wedge prism,
the teeth's rounds and the rounded tooth as extruded profiles; checked against hand-computed volumes and
point membership, and the wedge against the half spaces intersected one after another."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
import pytest

from core.joints.held_node import _corner_fillet, _end_rounded_box, _half_space, _shape, cone_cell

C0 = np.array([1.0, 2.0, 3.0])
BEAMS = {k: np.array(v, dtype=float) for k, v in enumerate([(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)])}
# a frame as cycle_teeth makes it: u along the cone plane, n across it, e3 = u x n
U = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
N = np.array([1.0, -1.0, 0.0]) / math.sqrt(2)
FRAME = (U, N, np.cross(U, N))


def _at(s: float, n: float, z: float) -> bd.Vector:
    return bd.Vector(*(C0 + s * FRAME[0] + n * FRAME[1] + z * FRAME[2]))


@pytest.mark.parametrize("clearance", [0.0, 0.2])
def test_wedge_cell_is_the_hand_computed_quadrant(clearance):
    a, height = 40.0, 30.0
    block = bd.Solid.make_box(2 * a, 2 * a, height, bd.Plane(origin=tuple(C0 - (a, a, 10.0))))
    cell = _shape(cone_cell(block, C0, BEAMS, 400.0, 0, clearance))
    # beam +x keeps x - y >= C/sqrt2 and x + y >= C/sqrt2 (x >= C/2 follows): a triangle of area (a - C/sqrt2)^2
    assert cell.volume == pytest.approx((a - clearance / math.sqrt(2)) ** 2 * height, rel=1e-9)
    one_by_one = block
    for j in (1, 2, 3):
        n = (BEAMS[0] - BEAMS[j]) / np.linalg.norm(BEAMS[0] - BEAMS[j])
        one_by_one = _shape(one_by_one.intersect(_half_space(C0 + clearance / 2 * n, n, 400.0)))
    assert _shape(cell.cut(one_by_one)).volume < 1e-6 and _shape(one_by_one.cut(cell)).volume < 1e-6


@pytest.mark.parametrize("toward", [(1, 1), (1, -1), (-1, 1), (-1, -1)])
def test_corner_fillet_is_the_square_minus_the_quarter_disc(toward):
    r, n_range, corner = 3.0, (-0.1, 9.0), (18.0, 5.0)
    fil = _corner_fillet(C0, FRAME, corner, toward, r, n_range)
    assert fil.is_valid
    assert fil.volume == pytest.approx((1 - math.pi / 4) * r * r * (n_range[1] - n_range[0]), rel=1e-9)
    (sc, zc), (ds, dz) = corner, toward
    near = _at(sc + ds * 0.2, 4.0, zc + dz * 0.2)  # beside the corner: in the round
    far = _at(sc + ds * (r - 0.2), 4.0, zc + dz * (r - 0.2))  # by the disc's centre: not
    outside = _at(sc - ds * 0.2, 4.0, zc + dz * 0.2)  # across the corner's edge
    assert fil.is_inside(near) and not fil.is_inside(far) and not fil.is_inside(outside)


@pytest.mark.parametrize("z_end,z_far", [(-10.0, 20.0), (20.0, -10.0)])
def test_end_rounded_box_rounds_its_two_edges_at_one_end(z_end, z_far):
    s_range, n_range, r = (5.0, 18.0), (-0.1, 9.0), 2.8
    box = _end_rounded_box(C0, FRAME, s_range, n_range, z_end, z_far, r)
    assert box.is_valid
    full = (s_range[1] - s_range[0]) * (n_range[1] - n_range[0]) * abs(z_far - z_end)
    assert box.volume == pytest.approx(full - 2 * (1 - math.pi / 4) * r * r * (n_range[1] - n_range[0]), rel=1e-9)
    e = 1.0 if z_far > z_end else -1.0
    for s in s_range:  # each corner at z_end is cut round, each at z_far stays square
        inward = 1.0 if s == s_range[0] else -1.0
        assert not box.is_inside(_at(s + inward * 0.1, 4.0, z_end + e * 0.1))
        assert box.is_inside(_at(s + inward * 0.1, 4.0, z_far - e * 0.1))
        assert box.is_inside(_at(s + inward * r, 4.0, z_end + e * 0.1))  # past the round: flat again


def test_two_heights_in_cnc3_rounds_the_teeth_about_their_setup_axes():
    """joint_post4_two_heights, cnc3 R 3, C 0.2: a valid design whose teeth (where they meet tenons) have
    rounds R (concave: the owner's, the pockets') and R - C (convex: the teeth, the receivers' edges) about
    axes across their cone planes (diagonals of x and y), read from the parts' B-rep; gaps C measured here."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape

    import core
    from core.joints.gallery import joint_post4_two_heights

    r, clearance = 3.0, 0.2
    result = core.design(joint_post4_two_heights(), process="cnc3", tool_radius=r, clearance=clearance)
    assert result.valid, result.reason
    rec = result.record
    assert rec["machining"]["ok"] and rec["kinematic"]["heights"] == 2
    assert all(t["width_mm"] >= 2 * r and t["height_mm"] >= 2 * r for t in rec["kinematic"]["teeth"])
    for beam in result.parts[1:]:
        diagonal = set()
        for f in beam.faces():
            if f.geom_type != bd.GeomType.CYLINDER:
                continue
            cyl = BRepAdaptor_Surface(f.wrapped).Cylinder()
            d = cyl.Axis().Direction()
            if abs(abs(d.X()) - math.sqrt(0.5)) < 1e-9 and abs(abs(d.Y()) - math.sqrt(0.5)) < 1e-9:
                diagonal.add(round(cyl.Radius(), 9))
        assert diagonal == {r, r - clearance}, diagonal
    beams = result.parts[1:]
    for k, b in enumerate(beams):  # neighbours (teeth, pockets, rounds) and opposite beams: C apart
        for other in beams[k + 1 :]:
            dist = BRepExtrema_DistShapeShape(b.wrapped, other.wrapped)
            assert dist.IsDone() and dist.Value() == pytest.approx(clearance, abs=1e-6)
