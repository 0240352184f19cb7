"""The holding predicted from the kinematic model alone (core.kinematic_design.holding_predict): hand-computed
areas, the ranking of candidates by it, and agreement with an independent measurement on the final B-rep."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

from core.kinematic_design.holding_predict import HoldingPredictor, predict_holding
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, Tooth
from core.model.shape_probe import ShapeProbe
from core.realize.realization import realize
from tests.assemblies import box
from tests.test_holding import _sliding_area_by_faces

DIRS = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])


@pytest.fixture(scope="module")
def slab_probe() -> ShapeProbe:
    """A 100 x 60 x 40 mm box centred on the origin: the pair plane x = 0 cuts a 60 x 40 section."""
    return ShapeProbe.from_any(box((-50, -30, -20), (50, 30, 20)))


def _model(*teeth: Tooth) -> InterfaceModel:
    return InterfaceModel(DIRS, ReferenceSphere([0, 0, 0], 5.0), [PairInterface(0, 1, [1, 0, 0], list(teeth))])


def _tooth(half_u: float, half_v: float, depth: float) -> Tooth:
    """Owned by part 0, centred on the plane, axis_u along y, reaching depth mm into part 1 (-x)."""
    return Tooth([0, 0, 0], [0, 1, 0], half_u, half_v, depth, owner=0)


def test_predicted_areas_are_the_hand_computed_ones(slab_probe):
    plain = predict_holding(_model(), slab_probe)
    assert plain.area == pytest.approx(2400, rel=0.01) and plain.sliding_area == 0
    # a 20 x 10 x 15 tooth: walls 2 (20 + 10) 15 = 900 slide; its cap replaces its footprint
    small = predict_holding(_model(_tooth(10, 5, 15)), slab_probe)
    assert small.sliding_area == pytest.approx(900, rel=0.01)
    assert small.sliding_share == pytest.approx(900 / 3300, abs=0.01)
    assert small.min_section_width == pytest.approx(10)
    # a ridge across the whole 60 mm section (80 long): its end walls are outside the shape, the cap
    # and footprint are clipped to 60 x 10
    ridge = predict_holding(_model(_tooth(40, 5, 15)), slab_probe)
    assert ridge.sliding_area == pytest.approx(2 * 60 * 15, rel=0.01)
    assert ridge.area == pytest.approx(2400 + 1800, rel=0.01)


def test_ranking_prefers_the_higher_predicted_share(slab_probe):
    pred = HoldingPredictor(slab_probe)
    nub, tenon, wide = _model(_tooth(4, 4, 6)), _model(_tooth(10, 5, 15)), _model(_tooth(10, 10, 15))
    shares = [pred.predict(m).sliding_share for m in (nub, tenon, wide)]
    assert shares[0] < shares[1] < shares[2]
    assert sorted([nub, wide, tenon], key=pred.key) == [wide, tenon, nub]
    # a second tooth of the other owner (2 mm apart along z) adds its walls: a larger share
    twin = _model(_tooth(10, 5, 15), Tooth([0, 0, 12], [0, 1, 0], 10, 5, 15, owner=1))
    assert pred.predict(twin).sliding_share > shares[1]


def test_prediction_agrees_with_the_brep():
    """A ball cut by the plane x = 0 with a ridge through its surface and a blind tooth, realized as exact
    parts: the prediction against the parts' faces (an OCCT Common of coplanar opposite planar faces,
    sliding when the normal is perpendicular to d_0 - d_1), within 2 points of share."""
    ball = bd.Solid.make_sphere(30)
    model = _model(
        Tooth([0, -12, 0], [0, 0, 1], 40, 5, 14, owner=0),  # 80 long: a ridge through the ball's surface
        Tooth([0, 12, 0], [0, 0, 1], 12, 5, 10, owner=1),
    )
    parts = list(realize(ball, model).parts)
    (slide, total), *rest = _sliding_area_by_faces(parts, DIRS).values()
    assert not rest and slide > 1500  # one interface, and both teeth's walls were built
    pred = predict_holding(model, ShapeProbe.from_any(ball))
    assert pred.sliding_share == pytest.approx(slide / total, abs=0.02)
    assert pred.sliding_area == pytest.approx(slide, rel=0.03)
    assert pred.area == pytest.approx(total, rel=0.03)


def test_prediction_of_cnc3_teeth_agrees_with_the_measured_holding():
    """cnc3 teeth (R 3 mm, C 0.2 mm: footprint corners R - C/2, the tooth C/2 smaller and its hole C/2
    larger) of the minimum width 2R + C: only the walls' straight sides are planar contact.  The prediction
    against core.fabrication.holding on the final parts (contacts found by core.verify within the gap,
    curved rounds left out, as the pipeline measures a cnc3 design), within 1.5 points of share; the
    square-tooth model, blind to the rounds, is more than 3 points off."""
    import core
    from core.fabrication.holding import holding_section

    R, C = 3.0, 0.2
    ball = bd.Solid.make_sphere(30)
    model = _model(
        Tooth([0, -12, 0], [0, 0, 1], 40, R + C / 2, 14, owner=0),  # a 6.2 mm ridge through the surface
        Tooth([0, 10, 0], [0, 0, 1], R + C / 2, R + C / 2, 10, owner=1),  # a 6.2 mm square peg: rounds only
    )
    real = realize(ball, model, clearance=C, tooth_corner=R - C / 2)
    measured = holding_section(core.verify(list(real.parts), directions=DIRS, gap=C, curved=False))
    probe = ShapeProbe.from_any(ball)
    pred = predict_holding(model, probe, tooth_corner=R - C / 2, clearance=C)
    assert measured["sliding_area"] > 500  # the ridge's long walls were built and touch
    assert pred.sliding_share == pytest.approx(measured["sliding_share"], abs=0.015)
    assert pred.sliding_area == pytest.approx(measured["sliding_area"], rel=0.05)
    # the peg's walls keep 2R + C - 2 (R - C/2) of plane between its rounds (the built tooth: 2R less the
    # rounds of R - C), as measured; the ridge's end walls lie outside the ball and do not count
    assert pred.min_section_width == pytest.approx(C + C)
    assert measured["min_section_width"] == pytest.approx(pred.min_section_width, abs=1e-6)
    square = predict_holding(model, probe)
    assert abs(square.sliding_share - measured["sliding_share"]) > 0.03
