"""The bowl holds by its faces (issue 10 item 7, the paper's Fig. 13): a small thin-walled bowl designed with
the defaults (the cone centre found on its axis, fingers across its shell) has several times the sliding
contact of the same bowl cut the traditional way (sectors joined by one mortise and tenon each), both
measured here from the B-rep faces alone."""

from __future__ import annotations

import numpy as np
import pytest

import core
from core.shapes import bowl, mortise_tenon_bowl
from tests.test_holding import _sliding_area_by_faces

SCALE = 0.5  # half the Table 1 bowl: 60 mm across, a 6 mm shell
RATIO = 4.74  # the paper's Fig. 13 ratio (the Table 1 bowl with the defaults: 5.00x; docs/design.md 15)


@pytest.fixture(scope="module")
def small_bowl():
    shape = bowl(60.0 * SCALE, 12.0 * SCALE, 20.0 * SCALE)
    res = core.design(shape, preset="planar3")  # no centre, no teeth_per_pair: what a user types
    return shape, res


def _sliding(parts, directions) -> float:
    """Sliding contact area (mm^2) summed over part pairs: faces whose normal is perpendicular to d_i - d_j."""
    return sum(s for s, _ in _sliding_area_by_faces(parts, np.asarray(directions, float)).values())


def test_small_bowl_slides_on_its_faces_against_its_mortise_and_tenon_cut(small_bowl):
    shape, res = small_bowl
    assert res.valid, res.reason
    centre = res.record["sphere"]["center"]
    assert np.hypot(centre[0], centre[1]) < 0.05 and res.record["centre_search"]["tried"][0]["on_axis"]
    assert res.record["realization"]["checks"]["thickness"]["ok"]  # the thin rule at the default tau
    report = core.verify(list(res.parts), directions=res.directions)  # the final B-rep, verified again
    assert report.unique_coordinate_motion, report.reason
    vols = sum(p.volume for p in res.parts)
    assert vols == pytest.approx(shape.volume, rel=1e-6)  # the parts tile the bowl
    mt_parts, mt_dirs = mortise_tenon_bowl(
        parts=3,
        tenon_radius=54.0 * SCALE,
        tenon_width=5.0 * SCALE,
        tenon_z=(-5.0 * SCALE, 9.0 * SCALE),
        tenon_depth=15.0 * SCALE,
        shape=shape,
    )
    assert core.verify(mt_parts, directions=mt_dirs).unique_coordinate_motion
    ours, theirs = _sliding(res.parts, res.directions), _sliding(mt_parts, mt_dirs)
    # hand-computed: the tenon's four walls, 2 x (2.5 + 7) x 7.5 mm^2 per joint, 3 joints
    assert theirs == pytest.approx(3 * 2 * (2.5 + 7.0) * 7.5, rel=1e-3)
    assert ours >= RATIO * theirs, (ours, theirs)
    # the design's own holding section agrees with the faces
    assert res.record["holding"]["sliding_area"] == pytest.approx(ours, rel=1e-3)
    # the fingers are 1.4 tau wide (core.kinematic_design.fingers.WIDTH): no contact section narrower than tau
    assert res.record["holding"]["min_section_width"] >= res.record["realization"]["checks"]["thickness"]["tau"]
