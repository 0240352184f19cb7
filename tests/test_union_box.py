"""core.geometry.bounds.union_box: the union of several shapes' optimal bounding boxes from the optimal boxes
of the faces at its extremes only, equal bit for bit to build123d's `bounding_box()` of each shape (OCCT's
AddOptimal on the whole solid) merged, on blends, cylinders, spheres, tori and cones, moved and rotated."""

from __future__ import annotations

import build123d as bd
import numpy as np
from rounded_part_data import rounded_part

import core.geometry.bounds as bounds
from core.physics.geometry import PartGeometry


def _merged_boxes(shapes) -> tuple[np.ndarray, np.ndarray]:
    boxes = [s.bounding_box() for s in shapes]  # optimal, on the shape as a whole (meshes cleaned first)
    lo = np.min([tuple(b.min) for b in boxes], axis=0)
    hi = np.max([tuple(b.max) for b in boxes], axis=0)
    return lo, hi


def _shapes() -> list[bd.Solid]:
    block = bd.Box(40, 30, 20).solid()
    rounded_box = block.fillet(4, block.edges())
    torus = bd.Torus(25, 6).solid().rotate(bd.Axis.X, 33).moved(bd.Location((60, -10, 5)))
    cone = bd.Cone(12, 3, 30).solid().rotate(bd.Axis.Y, 71).moved(bd.Location((-50, 20, 0)))
    ball = (bd.Sphere(18).solid() - bd.Box(40, 40, 40, align=(bd.Align.MIN,) * 3)).solids()[0]
    return [rounded_box.rotate(bd.Axis.Z, 17), torus, cone, ball.moved(bd.Location((0, 70, -30)))]


def test_equal_to_the_shapes_own_optimal_boxes_bit_for_bit(tmp_path):
    shapes = _shapes() + [rounded_part(tmp_path)]
    for group in ([s] for s in shapes):  # each alone
        lo, hi = bounds.union_box(group)
        want = _merged_boxes(group)
        assert np.array_equal(lo, want[0]) and np.array_equal(hi, want[1])
    lo, hi = bounds.union_box(shapes)  # all together: the extremes come from different shapes
    want = _merged_boxes(shapes)
    assert np.array_equal(lo, want[0]) and np.array_equal(hi, want[1])


def test_only_the_faces_at_the_extremes_get_an_optimal_box(tmp_path, monkeypatch):
    part = rounded_part(tmp_path)
    made = []
    real = bounds._box
    monkeypatch.setattr(bounds, "_box", lambda f, optimal: made.append(optimal) or real(f, optimal))
    bounds.union_box([part])
    n_faces = len(part.faces())
    assert made.count(False) == n_faces
    assert 1 <= made.count(True) <= n_faces // 3  # 11 of 42 faces


def test_the_stability_length_and_the_dropped_meshes_are_as_before(tmp_path):
    """PartGeometry.of: the diagonal of the parts' union box as from build123d's boxes, and the parts'
    meshes removed as build123d's bounding_box() removed them."""
    from core.geometry.tessellation import triangulate

    parts = _shapes()
    for p in parts:
        triangulate(p.wrapped, 0.5, angle=0.5)
    lo, hi = _merged_boxes(_shapes())
    geometry = PartGeometry.of(parts)
    assert geometry.length == float(np.linalg.norm(hi - lo))
    from OCP.BRep import BRep_Tool
    from OCP.TopLoc import TopLoc_Location

    assert all(BRep_Tool.Triangulation_s(f.wrapped, TopLoc_Location()) is None for p in parts for f in p.faces())
