"""The optimal bounding box of several shapes together, computed on the faces that can hold its extremes.

OCCT's optimal box of a solid (BRepBndLib.AddOptimal, what build123d's `bounding_box()` gives) is the
componentwise min / max of its faces' own optimal boxes (a face's box is its exact extent; a solid has no
free edges or vertices).  On blend surfaces each face's optimum costs milliseconds (the six rounded parts
of `design sphere --parts 6 --clearance 0.2 --fillet 1`: 0.29 s for 248 faces), yet only the faces at the
extremes decide.  So every face gets OCCT's cheap box first (BRepBndLib.Add without triangulation: poles
and tolerances, a superset of the exact extent), and along each of the six directions the faces are taken
in the order of their cheap bound and given their optimal box until no cheap bound can beat the best
optimal one.  The result is the same numbers as the union of the shapes' optimal boxes, bit for bit
(docs/design.md 17.23); the sphere's six parts: 7 optimal face boxes, 0.03 s.
Lengths in model units (mm).
"""

from __future__ import annotations

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRepBndLib import BRepBndLib

from core.geometry.topology import raw_faces

MARGIN = 1e-6  # relative to the cheap boxes' extent: a face whose cheap bound is this close still counts


def union_box(shapes) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi), each (3,): the union of the shapes' optimal bounding boxes (shapes without meshes: a
    face's triangulation would stand in for its surface, as in AddOptimal)."""
    faces = [f for s in shapes for f in raw_faces(s)]
    if not faces:
        raise ValueError("no faces to bound")
    cheap = _cheap_boxes(faces)
    margin = MARGIN * float(np.linalg.norm(cheap[:, 3:].max(axis=0) - cheap[:, :3].min(axis=0)))
    exact: dict[int, np.ndarray] = {}

    def optimal(i: int) -> np.ndarray:
        if i not in exact:
            exact[i] = np.array(_box(faces[i], optimal=True))
        return exact[i]

    lo, hi = np.empty(3), np.empty(3)
    for axis in range(3):
        lo[axis] = _extreme(cheap[:, axis], lambda i, a=axis: optimal(i)[a], margin)
        hi[axis] = -_extreme(-cheap[:, 3 + axis], lambda i, a=axis: -optimal(i)[3 + a], margin)
    return lo, hi


def face_boxes(shape) -> np.ndarray:
    """(n, 6) axis-aligned boxes (min xyz, max xyz; mm) of the shape's faces in faces() order, OCCT's cheap
    ones from the exact geometry (no mesh: a box never misses a face's point)."""
    return _cheap_boxes(raw_faces(shape))


def _cheap_boxes(faces) -> np.ndarray:
    return np.array([_box(f, optimal=False) for f in faces], dtype=float).reshape(-1, 6)


def _extreme(bounds: np.ndarray, value, margin: float) -> float:
    """min over i of value(i), where bounds[i] <= value(i): faces in bound order until none can be lower."""
    best = np.inf
    for i in np.argsort(bounds, kind="stable"):
        if bounds[i] > best + margin:
            break
        best = min(best, value(int(i)))
    return float(best)


def _box(face, optimal: bool) -> tuple[float, ...]:
    box = Bnd_Box()
    if optimal:
        BRepBndLib.AddOptimal_s(face, box, True, False)  # build123d's defaults
    else:
        BRepBndLib.Add_s(face, box, False)
    return box.Get()
