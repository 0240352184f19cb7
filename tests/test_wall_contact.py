"""The cnc3 wall rule (core.process.wall_contact, docs/design.md section 6.1) on hand-built models in a box:
widths, the tool radius that fits and the refusal computed by hand (R 3, C 0.2; no B-rep)."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import InputError
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, Tooth
from core.model.shape_probe import ShapeProbe
from core.process import make_process
from core.process.wall_contact import contacts_wide, narrow_teeth, wide_models
from tests.assemblies import box

R, C = 3.0, 0.2
CNC3 = make_process("cnc3", R, None, C)
DIRS = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])


@pytest.fixture(scope="module")
def probe() -> ShapeProbe:
    return ShapeProbe.from_any(box((-50, -30, -20), (50, 30, 20)))


def _model(width: float, depth: float = 10.0, length: float = 20.0) -> InterfaceModel:
    """One tooth on the plane x = 0 at the origin, width along z, length along y, depth mm into part 1."""
    tooth = Tooth([0, 0, 0], [0, 0, 1], width / 2, length / 2, depth, owner=0)
    return InterfaceModel(DIRS, ReferenceSphere([0, 0, 0], 5.0), [PairInterface(0, 1, [1, 0, 0], [tooth])])


def test_a_narrow_tooth_keeps_w_minus_2r_plus_c(probe):
    (t,) = narrow_teeth(_model(7.69), probe, CNC3)
    # 7.69 - 2 x 3 + 0.2 of plane between the rounds; 2R would need (7.69 + 0.2) / 4 = 1.9725 mm
    assert t.pair == (1, 2) and t.section == pytest.approx(1.89) and t.fit_radius == pytest.approx(1.9725)
    assert narrow_teeth(_model(7.69), probe, make_process()) == []  # the default process has no such rule


def test_a_4r_minus_c_tooth_passes_and_a_shallow_one_does_not(probe):
    assert narrow_teeth(_model(11.8), probe, CNC3) == []  # exactly 2R of plane
    (t,) = narrow_teeth(_model(11.8, depth=4.0), probe, CNC3)
    assert t.section == pytest.approx(3.8) and t.fit_radius == pytest.approx(1.9)  # (4 - 0.2) / 2


def test_a_ridge_through_the_shape_counts_its_long_walls_only(probe):
    # 80 mm long across the 60 mm box: its short walls (0.52 mm of plane) lie outside, its long ones keep
    # 80 - 5.8 along and 9.8 across inside
    assert narrow_teeth(_model(6.32, length=80.0), probe, CNC3) == []
    assert narrow_teeth(_model(6.32, length=50.0), probe, CNC3)[0].section == pytest.approx(0.52)


def test_wide_models_keeps_the_wide_ones_or_refuses_naming_the_radius(probe):
    wide, narrow, worse = _model(12.0), _model(7.69), _model(6.32)
    assert wide_models([narrow, wide], probe, CNC3) == [wide]
    assert wide_models([], probe, CNC3) == []
    with pytest.raises(InputError) as err:
        wide_models([worse, narrow], probe, CNC3)
    msg = str(err.value)
    # the nearer candidate (7.69 mm: fits at 1.97, rounded down) is the one named
    assert "keeps 1.89 mm of planar contact" in msg and "--tool-radius 1.9 or less" in msg, msg


def test_a_measured_section_under_2r_is_not_wide():
    assert contacts_wide({"min_section_width": 6.0 - 1e-12}, CNC3)
    assert not contacts_wide({"min_section_width": 5.9}, CNC3)
    assert contacts_wide({"min_section_width": 0.5}, make_process()) and contacts_wide({}, CNC3)
