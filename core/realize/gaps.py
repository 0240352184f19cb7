"""Measured gaps between mating planar faces of two parts (mm).

Two faces mate when their planes are parallel, facing each other, and at most `max_gap` apart;
the gap is BRepExtrema's distance between the two faces, which equals the plane separation
exactly when the faces overlap seen along the normal.  Planar face pairs are cheap for
BRepExtrema, whole curved solids are not (seconds each).
"""

from __future__ import annotations

from collections.abc import Iterator

import build123d as bd
import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.GeomAbs import GeomAbs_Plane
from OCP.TopAbs import TopAbs_REVERSED


def _planes(part: bd.Shape) -> list[tuple[bd.Face, np.ndarray, float]]:
    out = []
    for f in part.faces():
        ad = BRepAdaptor_Surface(f.wrapped)
        if ad.GetType() != GeomAbs_Plane:
            continue
        pl = ad.Plane()
        d, o = pl.Axis().Direction(), pl.Location()
        n = np.array([d.X(), d.Y(), d.Z()])
        if f.wrapped.Orientation() == TopAbs_REVERSED:
            n = -n
        out.append((f, n, float(n @ np.array([o.X(), o.Y(), o.Z()]))))
    return out


def planes_of(part: bd.Shape) -> list[tuple[bd.Face, np.ndarray, float]]:
    """The planar faces of a part with outward unit normal n and offset d (n.x = d), for reuse."""
    return _planes(part)


def _mating(a: bd.Shape, b: bd.Shape, max_gap: float, tol: float, planes_a=None, planes_b=None) -> Iterator[float]:
    """The gaps of mating_gaps, one facing face pair at a time (BRepExtrema per pair: lazy, so a
    caller that only asks whether two parts mate stops at the first pair)."""
    pa = planes_a if planes_a is not None else _planes(a)
    pb = planes_b if planes_b is not None else _planes(b)
    if not pa or not pb:
        return
    na = np.array([x[1] for x in pa])
    nb = np.array([x[1] for x in pb])
    da = np.array([x[2] for x in pa])
    db = np.array([x[2] for x in pb])
    # outward normals opposite, and b's plane (n_a.x = -d_b) at most max_gap beyond a's: numpy first,
    # BRepExtrema only on the few candidate pairs (mesh-made parts have thousands of planar faces)
    sep = -(da[:, None] + db[None, :])
    cand = np.argwhere((na @ nb.T <= -1 + 1e-9) & (sep >= -tol) & (sep <= max_gap + tol))
    for i, j in cand:
        fa, fb, sp = pa[i][0], pb[j][0], sep[i, j]
        # the constructor loads and performs: a second Perform() measured the pair again (half the stage)
        ext = BRepExtrema_DistShapeShape(fa.wrapped, fb.wrapped)
        if ext.IsDone() and abs(ext.Value() - max(sp, 0.0)) <= tol:
            yield float(ext.Value())


def mating_gaps(a: bd.Shape, b: bd.Shape, max_gap: float, tol: float, planes_a=None, planes_b=None) -> list[float]:
    """Gaps (mm) of every facing planar face pair of a and b whose planes are <= max_gap apart.

    planes_a / planes_b: planes_of(a) / planes_of(b) when the caller measures many pairs."""
    return list(_mating(a, b, max_gap, tol, planes_a, planes_b))


def mate(a: bd.Shape, b: bd.Shape, max_gap: float, tol: float, planes_a=None, planes_b=None) -> bool:
    """Do a and b have a facing planar face pair <= max_gap apart?  (bool(mating_gaps(...)) without
    measuring the pairs after the first.)"""
    return next(_mating(a, b, max_gap, tol, planes_a, planes_b), None) is not None
