"""What the stability stages need from the parts' B-rep, computed once per assembly.

Volumes and centroids come from one OCCT mass-property pass per part, the bounding box from one box per
part.  The surface point clouds (for the floor and the lowest part) are made on first use: the B-rep
vertices, plus tessellation nodes of the faces that are not flat polygons (a curved face, or a plane with a
curved edge).  A flat polygon's lowest points and its convex hull are among its vertices, so that cloud has
the same extremes as a full tessellation at a fraction of its cost on mesh-made parts (thousands of
triangular faces).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CLOUD_REL_DEFLECTION = 1e-3  # tessellation deflection of curved faces, as a fraction of the bbox diagonal


@dataclass
class PartGeometry:
    """solids: the K parts; volumes: (K,) mm^3; centroids: (K, 3) mm; length: bbox diagonal of all parts (mm)."""

    solids: list
    volumes: np.ndarray
    centroids: np.ndarray
    length: float
    _clouds: list[np.ndarray] | None = field(default=None, repr=False)

    @classmethod
    def of(cls, solids) -> "PartGeometry":
        from OCP.BRepGProp import BRepGProp
        from OCP.GProp import GProp_GProps

        solids = list(solids)
        vols, cents, lo, hi = [], [], [], []
        for s in solids:
            props = GProp_GProps()
            BRepGProp.VolumeProperties_s(s.wrapped, props)
            c = props.CentreOfMass()
            vols.append(props.Mass())
            cents.append((c.X(), c.Y(), c.Z()))
            box = s.bounding_box()
            lo.append(tuple(box.min))
            hi.append(tuple(box.max))
        length = float(np.linalg.norm(np.max(hi, axis=0) - np.min(lo, axis=0)))
        return cls(solids, np.array(vols, dtype=float), np.array(cents, dtype=float), length)

    def clouds(self) -> list[np.ndarray]:
        """Per part: (n, 3) surface points (mm) with the extremes of the part's surface (see the module doc)."""
        if self._clouds is None:
            self._clouds = [_cloud(s, CLOUD_REL_DEFLECTION * self.length) for s in self.solids]
        return self._clouds


def _cloud(solid, deflection: float) -> np.ndarray:
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.GeomAbs import GeomAbs_Line, GeomAbs_Plane
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_VERTEX
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    from core.geometry.topology import raw_faces

    pts = []
    ex = TopExp_Explorer(solid.wrapped, TopAbs_VERTEX)
    while ex.More():
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(ex.Current()))
        pts.append((p.X(), p.Y(), p.Z()))
        ex.Next()
    for face in raw_faces(solid):
        if BRepAdaptor_Surface(face).GetType() == GeomAbs_Plane:
            edges = TopExp_Explorer(face, TopAbs_EDGE)
            straight = True
            while edges.More() and straight:
                straight = BRepAdaptor_Curve(TopoDS.Edge_s(edges.Current())).GetType() == GeomAbs_Line
                edges.Next()
            if straight:
                continue
        BRepMesh_IncrementalMesh(face, deflection, False, 0.2, True)
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            continue
        trsf = loc.Transformation()
        for k in range(1, tri.NbNodes() + 1):
            p = tri.Node(k).Transformed(trsf)
            pts.append((p.X(), p.Y(), p.Z()))
    return np.array(pts, dtype=float).reshape(-1, 3)
