"""Per-interface sliding share and narrowest contact face (core.fabrication.faces), on hand-built
assemblies whose contact faces are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

import core
from tests.assemblies import sequential, square_peg
from core.errors import InputError
from core.fabrication import interface_metrics
from core.fabrication.faces import min_width


def test_square_peg_four_sliding_walls_and_a_separating_floor():
    built = square_peg()  # a 16 x 16 peg 15 mm deep in a blind hole
    (m,) = interface_metrics(core.verify(built.solids, directions=built.directions))
    assert m["parts"] == [0, 1] and m["regions"] == 5
    assert m["area"] == pytest.approx(4 * 16 * 15 + 16 * 16)
    assert m["sliding_area"] == pytest.approx(4 * 16 * 15)
    assert m["separating_area"] == pytest.approx(256) and m["blocking_area"] == 0
    assert m["sliding_share"] == pytest.approx(960 / 1216)
    assert m["min_section_width"] == pytest.approx(15.0)
    assert m["min_section_area"] == pytest.approx(240.0)


def test_telescoping_pegs_give_one_entry_per_pair():
    built = sequential()  # inner 10 x 10 peg 15 deep in the middle one, middle 20 x 20 peg 20 deep in the base
    inner, outer = interface_metrics(core.verify(built.solids))
    assert inner["parts"] == [0, 1] and outer["parts"] == [1, 2]
    assert inner["sliding_share"] == pytest.approx(600 / 700)
    assert outer["sliding_share"] == pytest.approx(1600 / 2000)
    assert (inner["min_section_width"], outer["min_section_width"]) == pytest.approx((10.0, 20.0))


def test_min_width_of_hand_computed_regions():
    # a 3-4-5 triangle: its smallest altitude is 12 / 5, onto the hypotenuse
    tri = np.array([[0, 0, 0], [4, 0, 0], [0, 3, 0]], float)
    assert min_width(tri, np.array([0, 0, 1.0])) == pytest.approx(2.4)
    # a 7 x 2 rectangle tilted in space, given with an interior point
    a, b = np.array([1, 1, 0]) / math.sqrt(2), np.array([0, 0, 1.0])
    rect = np.array(
        [o + x * a + y * b for o in [np.array([5, -3, 2.0])] for x, y in [(0, 0), (7, 0), (7, 2), (0, 2), (3, 1)]]
    )
    assert min_width(rect, np.cross(a, b)) == pytest.approx(2.0)


def test_a_report_without_regions_is_refused():
    with pytest.raises(InputError, match="core.verify"):
        interface_metrics(object())
