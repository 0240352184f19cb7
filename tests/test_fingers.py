"""Finger teeth across a thin wall (core.kinematic_design.fingers) on the dog bowl's 8-12 mm shell: the
growth's fins lie along the shell and are mostly skin; the fingers cross it, pass the thin-material rule on
the B-rep and hold by their faces."""

from __future__ import annotations

import numpy as np
import pytest

import core
from core.fabrication.holding import holding_section
from core.kinematic_design.kinematic import design_kinematic
from core.kinematic_design.presets import preset_directions
from core.realize import realize
from core.shapes import bowl

AXIS = {"center": [0.0, 0.0, -43.0], "radius": 4.0}  # the mortise-and-tenon cut's sector planes


@pytest.fixture(scope="module")
def bowl_fingers():
    shape = bowl()
    kin = design_kinematic(shape, preset_directions("planar3"), sphere=AXIS)
    return shape, kin


def test_fingers_cross_the_shell_and_rank_before_the_fins(bowl_fingers):
    shape, kin = bowl_fingers
    assert kin.valid and kin.objective["fingers"]
    cands = kin.objective["candidates"]
    fins = [c for c in cands if c["verified"] and not c["fingers"]]
    fingers = [c for c in cands if c["verified"] and c["fingers"]]
    assert fingers and fins and max(c["skin_share"] for c in fingers) < min(c["skin_share"] for c in fins)
    # the fins predict the larger sliding share (core.kinematic_design.holding_predict), yet the fingers
    # come first: the skin tier ranks before the predicted holding
    fin_shares = [c["predicted_sliding_share"] for c in fins if c["grown"]]
    finger_shares = [c["predicted_sliding_share"] for c in fingers]
    assert fin_shares and min(fin_shares) > max(finger_shares) > 0.4
    tau = kin.thin["tau"]
    # independent of the design's probe: OCCT's classifier on the B-rep input
    for pair in kin.model.pairs:
        assert len(pair.teeth) >= 2
        for t in pair.teeth:
            v = pair.tooth_vertices(t)  # base 0-3, cap 4-7 (Tooth.vertices order)
            assert 2 * min(t.half_u, t.half_v) >= 0.98 * tau
            u = t.axis_u / np.linalg.norm(t.axis_u)
            ends = [p for p in v if abs((p - t.center) @ u) > t.half_u * (1 - 1e-9)]
            assert len(ends) == 8  # every vertex lies on an end wall (+-half_u)
            for a, b in ((0, 3), (1, 2), (4, 7), (5, 6)):  # the end walls' edges: sampled, all outside
                for s in np.linspace(0, 1, 5):
                    assert not shape.is_inside(tuple(v[a] + s * (v[b] - v[a])))
            middle = v.mean(axis=0)  # the line through the finger, end to end
            line = [middle + f * t.half_u * u for f in np.linspace(-1, 1, 9)]
            assert any(shape.is_inside(tuple(p)) for p in line)  # it crosses the shell


def test_finger_bowl_passes_the_thin_rule_and_holds_by_its_faces(bowl_fingers):
    shape, kin = bowl_fingers
    real = realize(shape, kin.model)  # thin-material rule enforced (no allow_thin)
    assert real.checks["thickness"]["ok"]
    d = preset_directions("planar3")
    report = core.verify(list(real.parts), directions=d)
    assert report.unique_coordinate_motion, report.reason
    hold = holding_section(report)
    # the growth's fins reach more wall but are refused by the thin rule (docs/design.md section 15);
    # the fingers' walls are most of every interface
    assert hold["sliding_share"] > 0.4 and hold["min_sliding_share"] > 0.3
    assert hold["min_section_width"] >= 0.98 * kin.thin["tau"]
