"""Clearance for the partitions beyond cones (core.joints.held_node, core.joints.flat_cross): the offset
their construction uses, and the measured check of the gaps it made.

The partitions make the clearance C by construction (shifted cone planes, teeth smaller than their
pockets, beams cut by the held member grown by C).  `clearance_check` measures the result with
BRepExtrema instead of trusting the construction: every pair of final parts at least C apart.
Lengths in mm.
"""

from __future__ import annotations

from typing import Any

import build123d as bd

DIST_TOL = 1e-6  # relative: a pair closer than C (1 - DIST_TOL) fails the check


class ClearanceError(RuntimeError):
    """The clearance could not be made (an offset or a cut failed), with the part it failed on: the design
    fails with this reason (exit 1), it is no input error."""


def grown_solid(solid: bd.Solid, by: float, what: str) -> bd.Solid:
    """The solid offset outwards by `by` mm, planar faces moved, edges kept sharp; ClearanceError (naming
    `what`) when OCCT cannot make it."""
    from OCP.BRepOffset import BRepOffset_Skin
    from OCP.BRepOffsetAPI import BRepOffsetAPI_MakeOffsetShape
    from OCP.GeomAbs import GeomAbs_Intersection

    mk = BRepOffsetAPI_MakeOffsetShape()
    # coplanar faces merged first (the same solid): a cnc3 held part keeps them apart, which the offset trips on
    mk.PerformByJoin(
        bd.Solid(solid.wrapped).clean().wrapped, by, 1e-7, BRepOffset_Skin, False, False, GeomAbs_Intersection, False
    )
    if not mk.IsDone() or mk.Shape().IsNull():
        raise ClearanceError(f"the clearance offset of {what} failed; try a smaller --clearance or none")
    grown = bd.Solid(mk.Shape())
    if not grown.is_valid or grown.volume <= solid.volume:
        raise ClearanceError(
            f"the clearance offset of {what} is not a valid larger solid; try a smaller --clearance or none"
        )
    return grown


def _min_distance(a: bd.Solid, b: bd.Solid):
    """BRepExtrema's smallest distance between two solids, performed (the maxima are not searched: a
    quarter less time on rounded parts, the same minimum)."""
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.Extrema import Extrema_ExtFlag_MIN

    d = BRepExtrema_DistShapeShape()
    d.LoadS1(a.wrapped)
    d.LoadS2(b.wrapped)
    d.SetFlag(Extrema_ExtFlag_MIN)
    d.Perform()
    return d


def clearance_check(nominal: list[bd.Solid], final: list[bd.Solid], clearance: float) -> dict[str, Any]:
    """Measured gaps: per pair that touches in the nominal parts, the final parts' smallest distance (mm).

    ok: every pair of final parts is at least clearance (1 - DIST_TOL) apart (pairs that do not touch
    nominally are measured too: a cut must not bring them closer)."""
    pairs, worst = [], float("inf")
    for a in range(len(final)):
        for b in range(a + 1, len(final)):
            d = _min_distance(final[a], final[b])
            if not d.IsDone():
                raise ClearanceError(f"the distance between parts {a + 1} and {b + 1} could not be measured")
            worst = min(worst, d.Value())
            touch = _min_distance(nominal[a], nominal[b])
            if touch.IsDone() and touch.Value() < 1e-6:
                pairs.append({"pair": [a + 1, b + 1], "gap_mm": d.Value()})
    return {
        "clearance_mm": clearance,
        "min_distance_mm": worst,
        "contact_pairs": pairs,
        "ok": bool(worst >= clearance * (1 - DIST_TOL)),
    }
