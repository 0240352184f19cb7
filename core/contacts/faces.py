"""Face inventory of a set of solids: planes (outward normal, offset), bounding boxes, boundary loops.

Plain data for the contact finders.  Everything is in model units (mm); normals are the
outward normals of the face as oriented in its solid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.GCPnts import GCPnts_TangentialDeflection
from OCP.GeomAbs import GeomAbs_Line, GeomAbs_Plane
from OCP.GeomLib import GeomLib_IsPlanarSurface
from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED, TopAbs_WIRE
from OCP.Geom import Geom_Line
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape


def surface_type_name(face: TopoDS_Face) -> str:
    """'plane', 'cylinder', 'bspline_surface', ... for a face's underlying surface."""
    name = BRepAdaptor_Surface(face, False).GetType().name
    name = name.removeprefix("GeomAbs_")
    return "".join("_" + c.lower() if c.isupper() and k else c.lower() for k, c in enumerate(name))


@dataclass
class FaceTable:
    """All faces of all parts.

    faces:     the OCP faces, in part order.
    part:      (F,) part index of each face.
    planar:    (F,) True for a planar face (analytic plane, or a surface flat within tolerance).
    normal:    (F, 3) outward unit normal of planar faces (NaN rows for curved faces).
    origin:    (F, 3) a point on the plane of planar faces (NaN for curved).
    bbox:      (F, 6) xmin, ymin, zmin, xmax, ymax, zmax (slightly enlarged by OCCT tolerances).
    center:    (3,) centre of the bounding box of all parts; length: its diagonal (mm).
    """

    faces: list[TopoDS_Face]
    part: np.ndarray
    planar: np.ndarray
    normal: np.ndarray
    origin: np.ndarray
    bbox: np.ndarray
    center: np.ndarray
    length: float
    solids: list[TopoDS_Shape] = field(default_factory=list, repr=False)  # the parts, by part index
    _loops: dict[int, list[np.ndarray]] = field(default_factory=dict, repr=False)

    def loops(self, k: int, angular: float = 0.05, chord_rel: float = 1e-4) -> list[np.ndarray]:
        """Boundary loops of face k as (n, 3) point arrays, outer loop first (cached)."""
        if k not in self._loops:
            self._loops[k] = face_loops(self.faces[k], angular, chord_rel * self.length)
        return self._loops[k]


def _plane_of(face: TopoDS_Face, flat_tol: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(outward normal, point) when the face is planar, else None."""
    adaptor = BRepAdaptor_Surface(face, False)
    if adaptor.GetType() == GeomAbs_Plane:
        pln = adaptor.Plane()
    else:
        # spline or other surfaces that are flat (e.g. converted from meshes) still count as planes
        surf = BRep_Tool.Surface_s(face)
        test = GeomLib_IsPlanarSurface(surf, flat_tol)
        if not test.IsPlanar():
            return None
        pln = test.Plan()
    d, p = pln.Axis().Direction(), pln.Location()
    n = np.array([d.X(), d.Y(), d.Z()])
    if face.Orientation() == TopAbs_REVERSED:
        n = -n
    return n, np.array([p.X(), p.Y(), p.Z()])


def _bbox(shape: TopoDS_Shape) -> np.ndarray:
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box, False)
    if box.IsVoid():
        return np.full(6, np.nan)
    return np.array(box.Get())


def face_table(solids: list[TopoDS_Shape]) -> FaceTable:
    """Collect every face of every solid (OCP shapes, one per part)."""
    faces, part = [], []
    for k, solid in enumerate(solids):
        exp = TopExp_Explorer(solid, TopAbs_FACE)
        while exp.More():
            faces.append(TopoDS.Face_s(exp.Current()))
            part.append(k)
            exp.Next()
    boxes = np.array([_bbox(f) for f in faces]).reshape(-1, 6)
    lo, hi = np.nanmin(boxes[:, :3], axis=0), np.nanmax(boxes[:, 3:], axis=0)
    center = 0.5 * (lo + hi)
    length = float(np.linalg.norm(hi - lo))
    nf = len(faces)
    planar = np.zeros(nf, dtype=bool)
    normal = np.full((nf, 3), np.nan)
    origin = np.full((nf, 3), np.nan)
    for k, face in enumerate(faces):
        pl = _plane_of(face, 1e-9 * length)
        if pl is not None:
            planar[k] = True
            normal[k], origin[k] = pl
    return FaceTable(faces, np.asarray(part, dtype=int), planar, normal, origin, boxes, center, length, list(solids))


def _edge_points(edge, angular: float, chord: float) -> np.ndarray:
    """Points along an edge in the edge's own orientation (lines: the two ends)."""
    if isinstance(BRep_Tool.Curve_s(edge, 0.0, 0.0), Geom_Line):
        # straight edge: its oriented end vertices (cheaper than an adaptor)
        a = BRep_Tool.Pnt_s(TopExp.FirstVertex_s(edge, True))
        b = BRep_Tool.Pnt_s(TopExp.LastVertex_s(edge, True))
        return np.array([[a.X(), a.Y(), a.Z()], [b.X(), b.Y(), b.Z()]])
    curve = BRepAdaptor_Curve(edge)
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    if curve.GetType() == GeomAbs_Line:
        params = [t0, t1]
    else:
        disc = GCPnts_TangentialDeflection(curve, t0, t1, angular, chord, 4)
        params = [disc.Parameter(i) for i in range(1, disc.NbPoints() + 1)]
    pts = []
    for t in params:
        p = curve.Value(t)
        pts.append((p.X(), p.Y(), p.Z()))
    arr = np.array(pts)
    return arr[::-1] if edge.Orientation() == TopAbs_REVERSED else arr


def face_loops(face: TopoDS_Face, angular: float, chord: float) -> list[np.ndarray]:
    """Boundary wires of a face as closed point loops (last point not repeated), outer first."""
    outer = BRepTools.OuterWire_s(face)
    wires = []
    exp = TopExp_Explorer(face, TopAbs_WIRE)
    while exp.More():
        w = TopoDS.Wire_s(exp.Current())
        if w.IsSame(outer):
            wires.insert(0, w)
        else:
            wires.append(w)
        exp.Next()
    loops = []
    for w in wires:
        chunks = []
        wexp = BRepTools_WireExplorer(w, face)
        while wexp.More():
            edge = wexp.Current()
            if not BRep_Tool.Degenerated_s(edge):
                chunks.append(_edge_points(edge, angular, chord)[:-1])
            wexp.Next()
        if chunks:
            loop = np.vstack(chunks)
            if len(loop) >= 3:
                loops.append(loop)
    return loops
