"""The dogbone evidence (core.fabrication.corner_mates) on hand-built pockets: a tooth with coaxial
rounds of radius R - C is a rounded mate, a sharp tooth is not (that corner would need a dogbone),
an empty pocket needs no mate.  R = 3 mm, C = 0.2 mm."""

from __future__ import annotations

import build123d as bd

from core.fabrication.corner_mates import survey_corners

R, C = 3.0, 0.2
Z, MZ = [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]


def box(x0, x1, y0, y1, z0, z1) -> bd.Part:
    return bd.Pos((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2) * bd.Box(x1 - x0, y1 - y0, z1 - z0)


BLOCK = box(-30, 30, -30, 30, -15, 15)
POCKET = BLOCK - bd.fillet(box(-15, 15, -10, 10, 5, 15.5).edges().filter_by(bd.Axis.Z), R)


def tooth(corner: float | None) -> bd.Part:
    """A tooth in the pocket, C smaller on every side (clearance C), its vertical edges rounded by
    `corner` (None: sharp)."""
    t = box(-15 + C, 15 - C, -10 + C, 10 - C, 5 + C, 25)
    return t if corner is None else bd.fillet(t.edges().filter_by(bd.Axis.Z), corner)


def test_rounded_tooth_is_the_mate_of_every_pocket_round():
    s = survey_corners([POCKET, tooth(R - C)], BLOCK, [[Z], [MZ]], R, C)
    # the pocket's 4 concave rounds (the tooth's rounds are convex: not corners)
    assert (s.rounds, s.mated, s.free, s.unmated, s.sharp) == (4, 4, 0, [], [])


def test_sharp_tooth_leaves_every_pocket_round_unmated():
    s = survey_corners([POCKET, tooth(None)], BLOCK, [[Z], [MZ]], R, C)
    assert s.rounds == 4 and s.mated == 0 and s.free == 0
    assert len(s.unmated) == 4 and all(u["neighbours"] == [2] and u["part"] == 1 for u in s.unmated)


def test_empty_pocket_rounds_need_no_mate_and_sharp_corners_are_listed():
    sharp_pocket = BLOCK - box(-15, 15, -10, 10, 5, 15.5)
    s = survey_corners([POCKET, sharp_pocket], BLOCK, [[Z], [Z]], R, C)
    assert (s.rounds, s.mated, s.free, s.unmated) == (4, 0, 4, [])
    assert len(s.sharp) == 4 and all(c["part"] == 2 for c in s.sharp)


def test_square_tooth_in_a_dogboned_pocket_is_a_dogbone_not_unmated():
    """Dogbones: a sharp pocket whose four vertical corners are bored out by cylinders of radius R centred R
    from each corner along its bisector (the circle passes through the corner), a square tooth C smaller: its
    corners lie R - sqrt2 C from the bore's axis, inside the round by more than C, so it fits."""
    pocket = BLOCK - box(-15, 15, -10, 10, 5, 15.5)
    h = R / 2**0.5
    for x, y in ((15, 10), (-15, 10), (15, -10), (-15, -10)):
        cx, cy = x - h * (1 if x > 0 else -1), y - h * (1 if y > 0 else -1)
        pocket -= bd.Pos(cx, cy, 10.25) * bd.Cylinder(R, 10.5)
    s = survey_corners([pocket, tooth(None)], BLOCK, [[Z], [MZ]], R, C)
    assert s.rounds == 4 and s.mated == 0 and s.unmated == [] and s.sharp == []
    assert len(s.dogbones) == 4 and all(d["part"] == 1 and d["mates"] == [2] for d in s.dogbones)
    # the tooth's corner (14.8, 9.8) lies R - sqrt2 C from the bore's axis
    d = min(
        abs(((14.8 - b["origin"][0]) ** 2 + (9.8 - b["origin"][1]) ** 2) ** 0.5 - (R - 2**0.5 * C)) for b in s.dogbones
    )
    assert d < 1e-9
