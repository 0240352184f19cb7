"""The cnc3 record's bed area per setup (core.process.setups.bed_area): hand-computed on boxes, and against
an independent measure, the part's volume within a thin slab on the bed divided by the slab's height."""

import build123d as bd
import numpy as np
import pytest

from core.process.cnc3 import _fixture_note
from core.process.setups import bed_area, in_setup_frame


def _slab_area(part: bd.Shape, d: np.ndarray, eps: float = 1e-3) -> float:
    """The part's footprint on the bed in setup d, from a boolean: vol(part ∩ slab 0 <= z <= eps) / eps."""
    moved, _ = in_setup_frame(part, d)
    bb = moved.bounding_box()
    slab = bd.Pos(0, 0, eps / 2) * bd.Box(4 * bb.size.X + 10, 4 * bb.size.Y + 10, eps)
    common = moved & slab
    return float(common.volume / eps) if common.volume > 0 else 0.0


BOX = bd.Box(10, 20, 30)
NOTCHED = bd.Box(10, 20, 30) - bd.Pos(0, 5, -10) * bd.Box(10, 10, 10)  # the bottom's half y > 0 cut away
MITRED = bd.Box(100, 20, 20) - bd.Pos(50, -10, 0) * bd.Rot(0, 0, 45) * bd.Box(40, 40, 40)


@pytest.mark.parametrize(
    "part, d, by_hand",
    [
        (BOX, (0, 0, 1), 200.0),  # the bottom, 10 x 20
        (BOX, (0, -1, 0), 300.0),  # the face y = +10, 10 x 30
        (BOX, (1, 1, 0), 0.0),  # on an edge
        (NOTCHED, (0, 0, 1), 100.0),  # half the bottom is left (the notch's floor is 10 mm up)
        (MITRED, (-1, 1, 0), 400 * 2**0.5),  # on the mitre face, 20 x 20 sqrt 2
        (MITRED, (1, -1, 0), 0.0),  # the mitre cut from above (a floor): the beam stands on its heel edge
    ],
)
def test_bed_area_by_hand_and_by_slab(part, d, by_hand):
    d = np.asarray(d, float) / np.linalg.norm(d)
    got = bed_area(part, d)
    if by_hand is not None:
        assert got == pytest.approx(by_hand, rel=1e-9, abs=1e-9)
    slab = _slab_area(part, d)
    if got > 0:
        assert slab == pytest.approx(got, rel=1e-6)
    else:  # a line or point contact: the slab's "area" is a sliver that shrinks with the slab (a face's would not)
        assert got == 0.0 and slab > 5 * _slab_area(part, d, eps=1e-4)


def test_fixture_note_names_the_tilted_setups():
    assert _fixture_note([200.0, 15.0]) == ""
    assert _fixture_note([200.0, 0.0]) == "; setup 2 needs a fixture (no flat face on the bed)"
    assert _fixture_note([0.0, 3.0, 0.0]) == "; setups 1, 3 need a fixture (no flat face on the bed)"
