"""What the stability stages need from the parts' B-rep, computed once per assembly.

Volumes and centroids come from one OCCT mass-property pass per part, the length from the parts' union
box (core.geometry.bounds: optimal boxes only of the faces at its extremes).  The floor point clouds (for
the floor and the lowest part) are made on first use for one `up`: the B-rep vertices, plus tessellation
nodes of the faces that are not flat polygons (a curved face, or a plane with a curved edge).  A flat polygon's lowest points and its convex hull are among its vertices, so that
cloud has the same extremes as a full tessellation at a fraction of its cost on mesh-made parts (thousands
of triangular faces).  Only points within `tol` of the lowest point matter, so a curved face whose
geometric bounding box lies wholly above the lowest vertex + tol is not tessellated (on a sphere design
most faces): the points kept are exactly those of the full cloud that can be within tol of the lowest.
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
    _clouds: dict = field(default_factory=dict, repr=False)  # (up, tol) -> floor clouds

    @classmethod
    def of(cls, solids) -> "PartGeometry":
        from core.geometry.bounds import union_box
        from core.geometry.mass import mass_properties

        solids = list(solids)
        vols, cents = [], []
        for s in solids:
            vol, centre = mass_properties(s)
            vols.append(vol)
            cents.append(centre)
        drop_meshes(solids)  # as build123d's bounding_box() did here: later tessellations start from none
        lo, hi = union_box(solids)  # the union of the parts' optimal boxes (design.md 17.23)
        length = float(np.linalg.norm(hi - lo))
        return cls(solids, np.array(vols, dtype=float), np.array(cents, dtype=float), length)

    def floor_clouds(self, up: np.ndarray, tol: float) -> list[np.ndarray]:
        """Per part: (n, 3) surface points (mm) that hold every point of its surface cloud (see the module
        doc) lying within tol (mm) of the assembly's lowest point along `up` (maybe empty)."""
        key = (tuple(float(x) for x in up), float(tol))
        if key not in self._clouds:
            vertices = [_vertices(s) for s in self.solids]
            cut = min(float((v @ up).min()) for v in vertices if len(v)) + tol
            deflection = CLOUD_REL_DEFLECTION * self.length
            self._clouds[key] = [
                np.vstack([v, _curved_nodes(s, deflection, up, cut)]) for s, v in zip(self.solids, vertices)
            ]
        return self._clouds[key]


def drop_meshes(solids) -> None:
    """Remove the solids' triangulations, as PartGeometry.of does to them (as build123d's bounding_box,
    which it used, cleans a shape's mesh first): for callers that took the geometry's results from a side
    process."""
    from OCP.BRepTools import BRepTools

    for s in solids:
        BRepTools.Clean_s(getattr(s, "wrapped", s))


def _vertices(solid) -> np.ndarray:
    """The part's B-rep vertices, each once (in the order a vertex explorer first meets them)."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedMapOfShape

    found = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(solid.wrapped, TopAbs_VERTEX, found)
    pts = []
    for i in range(1, found.Extent() + 1):
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(found.FindKey(i)))
        pts.append((p.X(), p.Y(), p.Z()))
    return np.array(pts, dtype=float).reshape(-1, 3)


def _lowest_bound(face, up: np.ndarray) -> float:
    """A lower bound of up . p over the face: its geometric bounding box (not the tessellation's, which
    can cut inside a curved face)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.Add_s(face, box, False)
    lo = np.array(box.Get()[:3])
    hi = np.array(box.Get()[3:])
    return float(np.minimum(up * lo, up * hi).sum())


def _curved_nodes(solid, deflection: float, up: np.ndarray, cut: float) -> np.ndarray:
    """Tessellation nodes of the faces that are not flat polygons and may reach below `cut` along up."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.GeomAbs import GeomAbs_Line, GeomAbs_Plane
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    from core.geometry.topology import raw_faces

    pts = []
    for face in raw_faces(solid):
        if _lowest_bound(face, up) > cut:  # first: cheaper than the surface and edge types
            continue
        if BRepAdaptor_Surface(face).GetType() == GeomAbs_Plane:
            edges = TopExp_Explorer(face, TopAbs_EDGE)
            straight = True
            while edges.More() and straight:
                straight = BRepAdaptor_Curve(TopoDS.Edge_s(edges.Current())).GetType() == GeomAbs_Line
                edges.Next()
            if straight:
                continue
        # one face: OCCT's thread pool has nothing to share out, and a forked child (the design's stability
        # beside its verification, docs/design.md 17.19) waits forever on the pool it inherited
        BRepMesh_IncrementalMesh(face, deflection, False, 0.2, False)
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            continue
        trsf = loc.Transformation()
        for k in range(1, tri.NbNodes() + 1):
            p = tri.Node(k).Transformed(trsf)
            pts.append((p.X(), p.Y(), p.Z()))
    return np.array(pts, dtype=float).reshape(-1, 3)
