"""Contact area between an island and the other parts, from the split's shared faces (mm, mm^2).

The realization merges every island (a non-largest solid of a part) into the part it touches most.
The area counted is the same as core.realize.fabrication.contact_area's -- the island's faces whose
sample point (face_sample) lies within tol of the other solid's boundary -- but found without
hundreds of point-to-shell distance calls (599 BRepExtrema calls, 15 s on the bunny demo):

* a planar cut face touches another piece only along a coplanar face of it (pieces of one split do
  not overlap, so a face that crosses the plane cannot pass through the sample point): the sample is
  classified on the other solid's faces of the same plane (BRepClass_FaceClassifier, tolerance tol);
* a planar face off every cut plane lies on the input's surface, with the outside beyond it: no
  other piece can touch it;
* a curved face (a cnc3 tooth round, a curved input face) keeps the distance test.
"""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.GeomAbs import GeomAbs_Plane
from OCP.TopAbs import TopAbs_IN, TopAbs_ON
from OCP.gp import gp_Pnt

from core.realize.fabrication import face_sample

PARALLEL = 1e-9  # |1 - |n1.n2|| below this: the same plane direction (as plane_key_faces)


def _plane(face: bd.Face) -> tuple[np.ndarray, float] | None:
    ad = BRepAdaptor_Surface(face.wrapped)
    if ad.GetType() != GeomAbs_Plane:
        return None
    pl = ad.Plane()
    d, o = pl.Axis().Direction(), pl.Location()
    n = np.array([d.X(), d.Y(), d.Z()])
    return n, float(n @ np.array([o.X(), o.Y(), o.Z()]))


class IslandContacts:
    """Contact areas of islands against the current parts; the planes of each solid's faces are kept
    (by the solid's hash) so merged parts are read once."""

    def __init__(self, tol: float):
        self.tol = tol
        self._planes: dict[int, tuple[np.ndarray, np.ndarray, list[bd.Face]]] = {}

    def _faces_by_plane(self, solid: bd.Solid):
        key = hash(solid)
        if key not in self._planes:
            faces, ns, ds = [], [], []
            for f in solid.faces():
                p = _plane(f)
                if p is not None:
                    faces.append(f)
                    ns.append(p[0])
                    ds.append(p[1])
            self._planes[key] = (np.array(ns).reshape(-1, 3), np.array(ds), faces)
        return self._planes[key]

    def _touches(self, point: np.ndarray, normal: np.ndarray, solid: bd.Solid) -> bool:
        ns, ds, faces = self._faces_by_plane(solid)
        if not len(faces):
            return False
        near = np.flatnonzero((np.abs(np.abs(ns @ normal) - 1) < PARALLEL) & (np.abs(ns @ point - ds) <= self.tol))
        p = gp_Pnt(*map(float, point))
        for k in near:
            if BRepClass_FaceClassifier(faces[k].wrapped, p, self.tol).State() in (TopAbs_IN, TopAbs_ON):
                return True
        return False

    def areas(self, island: bd.Solid, is_cut: list[bool], parts: list[list[bd.Solid]], owner: int) -> list[float]:
        """Per part (0 for `owner`): the area (mm^2) of the island's faces on the boundary of each of
        its solids, summed over them.  is_cut: per island face (island.faces() order), True on a cut
        plane (plane_key_faces)."""
        samples = []
        for f, cut in zip(island.faces(), is_cut):
            plane = _plane(f)
            if plane is not None and not cut:
                continue
            s = face_sample(f)
            if s is not None:
                samples.append((s[0], s[1], None if plane is None else plane[0]))
        out = []
        for q, solids in enumerate(parts):
            total = 0.0
            if q != owner:
                for b in solids:
                    for point, a, normal in samples:
                        if normal is not None:
                            hit = self._touches(point, normal, b)
                        else:
                            hit = bd.Compound(b.faces()).distance_to(bd.Vector(*point)) <= self.tol
                        total += a if hit else 0.0
            out.append(total)
        return out
