"""The work the thin-aware centre search, the kinematic stage and the realizations' thin pre-screens share
(issue #10 item 6): cached, it gives the answers computed afresh, and a cached value is never handed out to
be changed."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

from core.errors import InputError
from core.fabrication.thickness import default_tau
from core.kinematic_design.presets import preset_directions
from core.model import cones, sphere
from core.model.shape_probe import ShapeProbe
from core.realize import thin_prescreen as tp


@pytest.fixture(scope="module")
def house() -> bd.Solid:
    """An 80 x 60 x 50 mm box under a 45 deg ridge roof (mm)."""
    body = bd.Solid.make_box(80, 60, 50).moved(bd.Location((-40, -30, 0)))
    roof = bd.Solid.make_box(60, 60, 60).moved(bd.Location((-30, -30, -30))).rotate(bd.Axis.Y, 45)
    return (body + roof.moved(bd.Location((0, 0, 50)))).solids()[0]


def test_the_cached_mesh_split_gives_the_fresh_answer(house):
    d = preset_directions("octa6")
    probe = ShapeProbe.from_any(house)
    centre = sphere.reference_sphere(probe).center
    part = cones.cone_partition(d, centre)
    tau = default_tau(house.bounding_box().diagonal)
    tp._SOURCES.clear()
    fresh = tp.bare_cones(house, part, centre, tau).to_dict()
    (entry,) = tp._SOURCES.values()  # the input's manifold was kept, with the split's cone regions
    assert len(entry[3]) == 1
    again = tp.bare_cones(house, part, centre, tau).to_dict()
    fresh.pop("seconds"), again.pop("seconds")
    assert again == fresh
    # another centre gets its own cone regions, cut from the same manifold
    tp.bare_cones(house, part, centre + np.array([5.0, 0.0, 0.0]), tau)
    assert len(tp._SOURCES) == 1 and len(entry[3]) == 2
    # a cached source with cones made afresh after it gives the same answer (creation order kept)
    entry[3].clear()
    third = tp.bare_cones(house, part, centre, tau).to_dict()
    third.pop("seconds")
    assert third == fresh


def test_the_rule_sphere_is_computed_once_per_probe_and_copied_out(house):
    probe = ShapeProbe.from_any(house)
    first = sphere.reference_sphere(probe)
    first.center[:] = 0.0  # a caller changing its copy changes nothing cached
    second = sphere.reference_sphere(probe)
    assert sphere._RULE_CACHE[id(probe)][1].center.tolist() == second.center.tolist()
    assert np.linalg.norm(second.center) > 1.0
    assert sphere._rule_sphere(probe).center.tolist() == second.center.tolist()
    with pytest.raises(InputError, match="radius was given without a centre"):
        sphere.reference_sphere(probe, radius=3.0)


def test_the_pairs_of_directions_are_cached_but_refusals_repeat():
    d = preset_directions("octa6")
    a = cones.cone_partition(d, [0, 0, 0])
    b = cones.cone_partition(d, [1, 2, 3])
    assert a.pairs == b.pairs and a.pairs is not b.pairs and len(a.pairs) == 12
    # the same pairs as the LPs give afresh
    assert a.pairs == [(i, j) for i in range(6) for j in range(i + 1, 6) if cones._adjacent(a.directions, i, j)]
    inside = np.vstack([d, [[0.1, 0.0, 0.0]]])  # a direction inside the others' hull has no cone
    for _ in range(2):
        with pytest.raises(cones.DirectionsError, match="direction 7 lies inside the convex hull"):
            cones.cone_partition(inside, [0, 0, 0])
