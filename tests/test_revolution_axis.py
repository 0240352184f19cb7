"""The axis of a body of revolution (core/model/revolution.py) and the centre search's use of it
(core/kinematic_design/thin_aware.py): the dog bowl's cone centre lands on its axis, where the planar3
cone planes are the mortise-and-tenon cut's meridian sector planes.

The axes are checked against the shapes' construction (how each solid was placed), not against the
moments the detection uses; the non-round shapes have two equal moments too and must be refused."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
import pytest

from core.kinematic_design.presets import preset_directions
from core.kinematic_design.thin_aware import thin_aware_centre
from core.model.revolution import revolution_axis
from core.model.shape_probe import ShapeProbe
from core.shapes import bowl, vase


def _distance_to_line(p, point, direction) -> float:
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    r = np.asarray(p, float) - np.asarray(point, float)
    return float(np.linalg.norm(r - (r @ d) * d))


def _tilted_cylinder() -> tuple[bd.Solid, np.ndarray, np.ndarray]:
    """A cylinder of radius 10, length 40, turned 30 deg about (1, 1, 0) and moved to (3, 4, 5): its axis
    is the local z axis turned the same way (Rodrigues by hand) through the moved origin."""
    solid = bd.Solid.make_cylinder(10, 40).moved(bd.Location((3, 4, 5), (1, 1, 0), 30))
    k, a = np.array([1.0, 1.0, 0.0]) / math.sqrt(2), math.radians(30)
    z = np.array([0.0, 0.0, 1.0])
    axis = z * math.cos(a) + np.cross(k, z) * math.sin(a) + k * (k @ z) * (1 - math.cos(a))
    return solid, np.array([3.0, 4.0, 5.0]), axis


def test_round_bodies_have_their_construction_axis():
    cyl, origin, axis = _tilted_cylinder()
    cone = bd.Solid.make_cone(10, 4, 20).moved(bd.Location((-7, 2, 1)))
    cases = [(cyl, origin, axis), (cone, (-7, 2, 1), (0, 0, 1)), (bowl(), (0, 0, 0), (0, 0, 1))]
    cases.append((vase(), (0, 0, 0), (0, 0, 1)))  # a spline profile revolved about z (coarser tessellation)
    for solid, point, direction in cases:
        probe = ShapeProbe.from_solid(solid)
        found = revolution_axis(probe)
        assert found is not None
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        assert abs(abs(found.direction @ d) - 1.0) < 1e-6
        diag = probe.diagonal
        # the found line is the construction's: its point lies on it, and so does a point 50 mm along it
        assert _distance_to_line(found.point, point, d) < 1e-3 * diag
        assert _distance_to_line(found.point + 50 * found.direction, point, d) < 1e-3 * diag


@pytest.mark.parametrize(
    "solid",
    [
        bd.Solid.make_box(20, 20, 50),  # two equal moments, four-fold only
        bd.extrude(bd.RegularPolygon(10, 6), 30).solid(),  # two equal moments, six-fold only
        bd.Solid.make_box(10, 20, 30),  # three different moments
        bd.Solid.make_sphere(10),  # three equal moments: no axis is singled out
        bd.Solid.make_cylinder(10, 40) + bd.Solid.make_box(4, 4, 6).moved(bd.Location((8, -2, 40))),  # a lug
    ],
    ids=["square_prism", "hexagonal_prism", "box", "sphere", "cylinder_with_lug"],
)
def test_shapes_that_are_not_round_have_no_axis(solid):
    assert revolution_axis(ShapeProbe.from_solid(solid)) is None


def test_the_bowl_centre_search_lands_on_its_axis_in_the_base():
    """Half the Table 1 bowl (outer radius 30, its base between z = -24 and -19 on the axis): the sphere
    rule's centre lies in the rim, the search's first centre on the axis passes and is kept."""
    shape = bowl(30.0, 6.0, 10.0)
    centre, log = thin_aware_centre(shape, shape, preset_directions("planar3"))
    assert centre is not None and log["tried"][0].get("on_axis") and log["tried"][-1]["excess"] <= 0.01
    assert math.hypot(centre[0], centre[1]) < 0.05  # on the z axis (the tessellation's centroid: 0.003 mm)
    assert -24.0 < centre[2] < -19.0
    assert math.hypot(*log["rule_centre"][:2]) > 5.0  # the rule's own centre is far off the axis
