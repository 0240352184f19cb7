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
import numpy as np

from core.geometry.bounds import face_boxes
from core.geometry.topology import raw_faces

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


TOUCH = 1e-6  # mm: nominal parts closer than this touch
FIRST_PAIRS = 8  # _touch: face pairs tried alone before all near faces together
CLASSIFY_TOL = 1e-7  # mm: the point-in-solid tolerance (OCCT's confusion)
BOX_MARGIN = 1e-3  # mm: _contains grows the outer solid's box by this before trusting "outside the box"


def _boundary(solid: bd.Solid, keep=None):
    """The solid's faces (those whose index is in keep, default all) as one compound, in face order."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    comp, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(comp)
    for k, f in enumerate(raw_faces(solid)):
        if keep is None or k in keep:
            builder.Add(comp, f)
    return comp


def _contains(outer: bd.Solid, inner: bd.Solid) -> bool:
    """Does a vertex of some shell of `inner` lie strictly inside `outer`?  Asked when the boundaries do
    not meet: then each shell of inner lies wholly inside or wholly outside outer."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Tool
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepClass3d import BRepClass3d_SolidClassifier
    from OCP.TopAbs import TopAbs_IN, TopAbs_SHELL, TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    box = Bnd_Box()  # encloses outer: a vertex outside it is not inside outer, without the classifier
    BRepBndLib.Add_s(outer.wrapped, box, False)
    box.Enlarge(BOX_MARGIN)
    shells = TopExp_Explorer(inner.wrapped, TopAbs_SHELL)
    while shells.More():
        # the shell's first vertex (what shell.vertices()[0] is), without wrapping every vertex of it
        point = BRep_Tool.Pnt_s(TopoDS.Vertex_s(TopExp_Explorer(shells.Current(), TopAbs_VERTEX).Current()))
        shells.Next()
        if box.IsOut(point):
            continue
        if BRepClass3d_SolidClassifier(outer.wrapped, point, CLASSIFY_TOL).State() == TopAbs_IN:
            return True
    return False


def _boundary_distance(a, b) -> float | None:
    """BRepExtrema's smallest distance (mm) between two face compounds (the maxima are not searched: a
    quarter less time on rounded parts, the same minimum); None when it fails."""
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.Extrema import Extrema_ExtFlag_MIN

    d = BRepExtrema_DistShapeShape()
    d.LoadS1(a)
    d.LoadS2(b)
    d.SetFlag(Extrema_ExtFlag_MIN)
    d.Perform()
    return float(d.Value()) if d.IsDone() else None


def _min_distance(a: bd.Solid, b: bd.Solid, what: str) -> float:
    """The smallest distance (mm) between two solids: between their boundaries (BRepExtrema on their
    faces), 0 when one lies inside the other.  BRepExtrema on the solids themselves finds the same value
    but classifies every vertex of each in the other first: half its time on a held node's parts."""
    dist = _boundary_distance(_boundary(a), _boundary(b))
    if dist is None:
        raise ClearanceError(f"the distance between {what} could not be measured")
    return 0.0 if dist > 0 and (_contains(a, b) or _contains(b, a)) else dist


def _touch(a: bd.Solid, b: bd.Solid, boxes: tuple[np.ndarray, np.ndarray] | None = None) -> bool:
    """Do two (nominal) solids touch (closer than TOUCH)?  Only faces whose boxes come within TOUCH of a
    box of the other's faces can: the closest such face pairs are tried one by one first (touching parts
    have one among them: their contact faces), then BRepExtrema runs on all those faces at once.
    boxes: the two solids' face_boxes, when the caller has them."""
    ba, bb = boxes if boxes is not None else (face_boxes(a), face_boxes(b))
    # per face pair, the gap between their boxes along each axis (<= 0 where they overlap)
    gaps = np.maximum(ba[:, None, :3] - bb[None, :, 3:], bb[None, :, :3] - ba[:, None, 3:]).max(axis=2)
    near = gaps <= TOUCH
    if near.any():
        fa, fb = raw_faces(a), raw_faces(b)
        order = np.argsort(gaps, axis=None, kind="stable")[: min(FIRST_PAIRS, int(near.sum()))]
        for i, j in zip(*np.unravel_index(order, gaps.shape)):
            dist = _boundary_distance(fa[int(i)], fb[int(j)])
            if dist is not None and dist < TOUCH:
                return True
        ka, kb = set(np.flatnonzero(near.any(axis=1)).tolist()), set(np.flatnonzero(near.any(axis=0)).tolist())
        dist = _boundary_distance(_boundary(a, ka), _boundary(b, kb))
        if dist is None:  # not measured: not counted as a contact pair (as before)
            return False
        if dist < TOUCH:
            return True
    return _contains(a, b) or _contains(b, a)


def clearance_check(nominal: list[bd.Solid], final: list[bd.Solid], clearance: float) -> dict[str, Any]:
    """Measured gaps: per pair that touches in the nominal parts, the final parts' smallest distance (mm).

    ok: every pair of final parts is at least clearance (1 - DIST_TOL) apart (pairs that do not touch
    nominally are measured too: a cut must not bring them closer)."""
    pairs, worst = [], float("inf")
    boxes = [face_boxes(p) for p in nominal]  # once per part, not once per pair
    for a in range(len(final)):
        for b in range(a + 1, len(final)):
            d = _min_distance(final[a], final[b], f"parts {a + 1} and {b + 1}")
            worst = min(worst, d)
            if _touch(nominal[a], nominal[b], (boxes[a], boxes[b])):
                pairs.append({"pair": [a + 1, b + 1], "gap_mm": d})
    return {
        "clearance_mm": clearance,
        "min_distance_mm": worst,
        "contact_pairs": pairs,
        "ok": bool(worst >= clearance * (1 - DIST_TOL)),
    }
