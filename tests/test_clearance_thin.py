"""The thin rule's clearance-driven repair predicted before the first build (core/realize/clearance_thin.py,
docs/design.md 17.12).  A box cut in two by the plane x = 50 with one tooth whose hole leaves a skin under
the face y = 60: 2.915 mm thick nominally (tau 2.615 mm), 2.415 mm once the clearance (1 mm) moves the hole's
wall out by 0.5 mm.  The skin is measured by hand; the predicted realization is compared with the one built
the old way (first build, final rule, repair, rebuild)."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

from core.fabrication.thickness import PartThinness, SurfaceThinness, ThinReport, ThinSpot, default_tau
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, Tooth
from core.realize import split_steps
from core.realize.clearance_thin import _one_side_per_tooth
from core.realize.context import RealizeOptions
from core.realize.realization import realize_steps

BOX = (100.0, 60.0, 60.0)
DIRS = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
CLEARANCE = 1.0
HALF_U, HALF_V, DEPTH = 25.0, 8.0, 10.0  # the tooth: 50 mm along z, 16 mm along y, 10 mm into part 2


def _model(skin: float) -> InterfaceModel:
    """Part 1 (x > 50) owns a tooth reaching 10 mm into part 2, its +y wall `skin` mm below y = 60."""
    centre = np.array([50.0, 30.0, 30.0])
    part = cone_partition(DIRS, centre)
    (i, j) = part.pairs[0]
    normal = part.pair_normal(i, j)
    tooth = Tooth([50.0, BOX[1] - skin - HALF_V, 30.0], [0.0, 0.0, 1.0], HALF_U, HALF_V, DEPTH, owner=0)
    return InterfaceModel(DIRS, ReferenceSphere(centre, 5.0), [PairInterface(i, j, normal, [tooth])])


def _realize(model: InterfaceModel, monkeypatch, predict: bool):
    """The realization and the +y wall (mm, nominal) of the tooth of every model the B-rep split cut."""
    box = bd.Solid.make_box(*BOX)
    walls: list[float] = []
    split = split_steps.split_shape

    def spy(shape, m, *args, **kwargs):
        t = m.pairs[0].teeth[0]
        walls.append(float(t.center[1] + t.half_v))
        return split(shape, m, *args, **kwargs)

    monkeypatch.setattr(split_steps, "split_shape", spy)
    opts = RealizeOptions(clearance=CLEARANCE, motion_check=False, predict_thin=predict)
    return realize_steps(box, model, opts), walls


def test_the_skin_the_clearance_thins_is_repaired_before_the_first_build(monkeypatch):
    tau = default_tau(float(np.linalg.norm(BOX)))
    skin = tau + 0.3  # 2.915 mm: the nominal rule passes, the clearance parts' skin is 2.415 mm < tau
    assert skin > tau > skin - CLEARANCE / 2
    real, walls = _realize(_model(skin), monkeypatch, predict=True)
    # every B-rep split (nominal, clearance) was of the repaired model: its +y wall pulled back by tau
    pulled = BOX[1] - skin - tau
    assert walls and all(w == pytest.approx(pulled, abs=1e-9) for w in walls)
    rounds = real.checks["thickness"]["repairs"]
    assert len(rounds) == 1 and rounds[0]["predicted"]["clear_failure"]
    assert [c["pair"] for c in rounds[0]["changes"]] == [[1, 2]]
    # by hand: part 2's thin area is the skin's two sides over the hole (10 x 51 mm each) in its
    # 20440 mm^2 (box half 49.5 long, the hole's walls and floor): 5.0 %, +- 3 standard errors
    hole_v, hole_u = 2 * (HALF_V + 0.5), 2 * (HALF_U + 0.5)
    area = 4 * 49.5 * 60 + 2 * 3600 - hole_v * hole_u + 2 * DEPTH * (hole_u + hole_v) + hole_u * hole_v
    share = 2 * DEPTH * hole_u / area
    predicted = rounds[0]["predicted"]["parts"][1]["share"]
    assert predicted == pytest.approx(share, abs=3 * np.sqrt(share * (1 - share) / 2000))
    assert real.checks["thickness"]["ok"]

    # built the old way (the first build, the final rule, its repair, the rebuild): the same parts
    old, old_walls = _realize(_model(skin), monkeypatch, predict=False)
    assert old_walls[0] == pytest.approx(BOX[1] - skin) and old_walls[-1] == pytest.approx(pulled)
    assert [c["after"] for c in old.checks["thickness"]["repairs"][0]["changes"]] == [
        c["after"] for c in rounds[0]["changes"]
    ]
    assert [p.volume for p in real.parts] == pytest.approx([p.volume for p in old.parts], rel=1e-9)


def test_a_skin_thick_enough_for_the_clearance_is_built_once(monkeypatch):
    tau = default_tau(float(np.linalg.norm(BOX)))
    skin = tau + CLEARANCE / 2 + 0.5  # 3.615 mm nominal, 3.115 mm with the clearance
    real, walls = _realize(_model(skin), monkeypatch, predict=True)
    assert all(w == pytest.approx(BOX[1] - skin) for w in walls)
    pred = real.checks["thin_prediction"]
    assert pred["ran"] and not pred["clear_failure"] and real.checks["thickness"]["repairs"] == []
    assert real.checks["thickness"]["ok"]


def _report(points: list[list[float]], tau: float) -> ThinReport:
    """Part 2 breaks the rule (excess 3 %) with a thin spot (share 0.5 %) at each point."""
    spots = [ThinSpot(p, 0.5, 0.005) for p in points]
    part = PartThinness(0.03, 0.5, spots, 2000, 1e4, part=2, excess=0.03)
    ok = PartThinness(0.0, None, [], 2000, 1e4, part=1)
    return ThinReport(tau, SurfaceThinness(0.0, None, [], 2000, 2e4), [ok, part])


def test_a_tooth_thin_on_two_sides_is_left_to_the_final_rule():
    tau = default_tau(float(np.linalg.norm(BOX)))
    model = _model(tau + 0.3)
    tooth = model.pairs[0].teeth[0]
    top = BOX[1] - 0.1  # above the tooth's +y wall (v side), over its middle
    beside = [45.0, tooth.center[1], 30.0 + HALF_U + 1.0]  # beyond its +z end (u side)
    # by hand: the +y point lies beyond the v side, the +z point beyond the u side (1 mm out)
    assert _one_side_per_tooth(model, _report([[45.0, top, 30.0]], tau))
    assert _one_side_per_tooth(model, _report([[45.0, top, 30.0], [42.0, top, 40.0]], tau))
    assert not _one_side_per_tooth(model, _report([[45.0, top, 30.0], beside], tau))
