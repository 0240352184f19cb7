"""How much of each face of a part lies on the input's own surface: the cnc3 checker's cut-face test
(docs/design.md section 6).  It reads only the faces' exact geometry, never a triangulation on them, so its
answer does not depend on which meshes ran before.

* A planar face: its region in its plane minus the union of the input's faces in the same plane (shapely),
  every boundary sampled from its edges' exact curves with a chord error of tol.  What is left off the
  input is the face's cut area; below the boundary strip's area (2 (tol + chord) x perimeter) it is none.
  With no planar input face in its plane but a curved one near (an input plane stored as a spline), it is
  judged as a curved face is.
* Any other face: a fixed (u, v) grid of points inside the face (its 2D classifier), each within tol of the
  input's boundary or not; the face is on the input only when every point is (then its cut area is 0,
  else the whole face's area).

The same rule per point (`InputSurface.on_input_at`, `points_on_input`: the thin rule's attribution of its thin
samples, design.md 7): a point of a planar face is on the input exactly when it lies outside the face's cut region;
a point of a curved face is on it when the face's grid is, else when the point, moved onto the face's exact
surface, is within tol of the input's boundary (as each grid point is asked).
Lengths in mm, areas in mm^2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from OCP.BRep import BRep_Tool
from OCP.Bnd import Bnd_Box
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GCPnts import GCPnts_TangentialDeflection
from OCP.GeomAbs import GeomAbs_Line, GeomAbs_Plane
from OCP.TopAbs import TopAbs_IN, TopAbs_REVERSED, TopAbs_VERTEX, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Face
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.gp import gp_Pnt, gp_Pnt2d
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from core.fabrication import probes

GRID = 9  # (u, v) grid per side on a curved face (GRID^2 points, fewer where outside the face)
FINE_GRID = 33  # a curved face that no GRID point falls in (a sliver) is tried again at this grid
ANGULAR_DEFLECTION = 0.05  # rad between boundary samples on a curved edge (the chord error tol rules too)

Frame = tuple[np.ndarray, np.ndarray, np.ndarray]  # origin, x and y of a plane (mm)


@dataclass
class FaceCover:
    """One face against the input's surface: cut_area (mm^2) is off it, 0 when the face lies wholly on it.
    cut_region: for a planar face only partly on it, the cut part in the plane's (x, y) frame (else None)."""

    cut_area: float
    cut_region: BaseGeometry | None = None
    frame: Frame | None = None

    def to_3d(self, xy: np.ndarray) -> np.ndarray:
        """Points (n, 3) of the face's plane at frame coordinates xy (n, 2)."""
        assert self.frame is not None
        o, x, y = self.frame
        return o + xy[:, :1] * x + xy[:, 1:] * y


def _edge_points(edge, chord: float) -> np.ndarray:
    """Points (n, 3) along the edge in the wire's direction, its last point left off (the next edge's first)."""
    curve = BRepAdaptor_Curve(edge)
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    if curve.GetType() == GeomAbs_Line:
        ts = [t0, t1]
    else:
        sampler = GCPnts_TangentialDeflection(curve, ANGULAR_DEFLECTION, chord)
        ts = [sampler.Parameter(i) for i in range(1, sampler.NbPoints() + 1)]
    pts = np.array([curve.Value(t).Coord() for t in ts])
    if edge.Orientation() == TopAbs_REVERSED:
        pts = pts[::-1]
    return pts[:-1]


def boundary_loops(face: TopoDS_Face, chord: float) -> list[np.ndarray]:
    """The face's wires as closed point loops (n, 3), the outer wire first."""
    outer = BRepTools.OuterWire_s(face)
    loops: list[np.ndarray] = []
    exp = TopExp_Explorer(face, TopAbs_WIRE)
    while exp.More():
        wire = TopoDS.Wire_s(exp.Current())
        exp.Next()
        walk = BRepTools_WireExplorer(wire, face)
        chunks = []
        while walk.More():
            edge = walk.Current()
            walk.Next()
            if not BRep_Tool.Degenerated_s(edge):
                chunks.append(_edge_points(edge, chord))
        if chunks:
            loop = np.vstack(chunks)
            loops.insert(0, loop) if wire.IsSame(outer) else loops.append(loop)
    return loops


def _region(loops: list[np.ndarray], frame: Frame) -> BaseGeometry:
    """The area inside the outer loop and outside the others, in the plane's frame."""
    o, x, y = frame

    def flat(loop: np.ndarray) -> BaseGeometry:
        if len(loop) < 3:
            return Polygon()
        rel = loop - o
        # a loop that touches itself repairs into polygons and stray lines: the area is the polygons'
        fixed = shapely.get_parts(shapely.make_valid(Polygon(np.column_stack([rel @ x, rel @ y]))))
        return shapely.union_all([g for g in fixed if g.geom_type in ("Polygon", "MultiPolygon")])

    region = flat(loops[0]) if loops else Polygon()
    for hole in loops[1:]:
        region = region.difference(flat(hole))
    return region


def _plane_of(face: TopoDS_Face) -> tuple[Frame, np.ndarray]:
    """The plane's frame (origin, x, y) and unit normal (its own, not the face's orientation)."""
    ax3 = BRepAdaptor_Surface(face).Plane().Position()
    o, x, y = (np.array(v.Coord()) for v in (ax3.Location(), ax3.XDirection(), ax3.YDirection()))
    return (o, x, y), np.cross(x, y)


class InputSurface:
    """The input's faces, asked face by face how much of a part's face lies on them (module docstring)."""

    def __init__(self, faces: list[TopoDS_Face], tol: float, cos_tol: float):
        """tol (mm): on-surface distance and boundary chord error; cos_tol: two planes' normals are parallel
        above this cosine."""
        self._faces, self._tol, self._cos_tol = faces, tol, cos_tol
        self._near = probes.BoundaryDistance(faces, tol)
        self._planes: dict[int, tuple[Frame, np.ndarray] | None] = {}  # by face index, when first asked
        self._loops: dict[int, list[np.ndarray]] = {}
        self._own: TopTools_IndexedMapOfShape | None = None  # the input's faces by shape (on_input_at)

    def _plane(self, k: int) -> tuple[Frame, np.ndarray] | None:
        """Input face k's plane (frame, normal), None when it is not planar; a mesh input's thousands of faces
        are asked only near the faces judged."""
        if k not in self._planes:
            f = self._faces[k]
            self._planes[k] = _plane_of(f) if BRepAdaptor_Surface(f).GetType() == GeomAbs_Plane else None
        return self._planes[k]

    def _input_loops(self, k: int) -> list[np.ndarray]:
        if k not in self._loops:
            self._loops[k] = boundary_loops(self._faces[k], self._tol)
        return self._loops[k]

    def cover(self, face: TopoDS_Face, area: float) -> FaceCover:
        """How much of the part's face (of area mm^2) is off the input's surface."""
        if BRepAdaptor_Surface(face).GetType() == GeomAbs_Plane:
            return self._planar_cover(face, area)
        return FaceCover(0.0 if self._grid_on_input(face) else area)

    def _coplanar(self, loops: list[np.ndarray], normal: np.ndarray) -> list[int]:
        """The input's planar faces whose plane holds every boundary point of the part's face."""
        pts = np.vstack(loops)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        out = []
        for k in self._near.faces_meeting(lo, hi):
            plane = self._plane(int(k))
            if plane is None or abs(float(plane[1] @ normal)) < self._cos_tol:
                continue
            (o, _, _), n = plane
            if np.all(np.abs((pts - o) @ n) <= self._tol):
                out.append(int(k))
        return out

    def _planar_cover(self, face: TopoDS_Face, area: float) -> FaceCover:
        chord = self._tol
        loops = boundary_loops(face, chord)
        if not loops:
            return FaceCover(area)
        frame, normal = _plane_of(face)
        under = self._coplanar(loops, normal)
        if not under:
            # no planar input face in its plane; an input plane stored as a spline (STEP from other systems)
            # is asked point by point, as a curved face is
            return FaceCover(0.0 if self._near_curved(loops) and self._grid_on_input(face) else area)
        region = _region(loops, frame)
        stock = shapely.union_all([_region(self._input_loops(k), frame) for k in under])
        cut = region.difference(stock)
        # the strip along the boundary where two samplings of one edge may part: not an area of its own
        slack = 2.0 * (self._tol + chord) * region.length
        if cut.area <= slack:
            return FaceCover(0.0)
        if region.area - cut.area <= slack:
            return FaceCover(area)
        return FaceCover(float(cut.area), cut, frame)

    def on_input_at(self, face: TopoDS_Face, points: np.ndarray) -> np.ndarray:
        """Per point (n, 3) on the face, or on a triangulation of it: True where it lies on the input's surface
        (module docstring; the per-point form of cover(), so a face partly on the input splits exactly)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if self._is_input_face(face):  # the input's own face, kept by the cut (shared shape): on it wholly
            return np.ones(len(points), dtype=bool)
        if BRepAdaptor_Surface(face).GetType() == GeomAbs_Plane:
            lo, hi = _face_box(face)
            if not self._plane_may_hold(face, lo, hi):
                # no planar input face in its plane (so _coplanar finds none): what _planar_cover then
                # decides, without sampling its boundary (thousands of points on a cone plane's arcs)
                return np.full(len(points), self._near_curved([np.vstack([lo, hi])]) and self._grid_on_input(face))
            cover = self._planar_cover(face, probes.face_area(face))
            if cover.cut_region is None or cover.frame is None:
                return np.full(len(points), cover.cut_area == 0.0)
            o, x, y = cover.frame
            rel = points - o
            return ~shapely.contains_xy(cover.cut_region, rel @ x, rel @ y)
        if self._grid_on_input(face):
            return np.ones(len(points), dtype=bool)
        # a triangulation's point lies up to its deflection off the surface: ask the exact surface's point
        exact = _onto_surface(face, points)
        if not len(exact):
            return np.zeros(0, dtype=bool)
        among = self._near.faces_meeting(exact.min(axis=0), exact.max(axis=0))
        return np.array([self._near.near(p, among) for p in exact], dtype=bool)

    def _is_input_face(self, face: TopoDS_Face) -> bool:
        """The face is one of the input's faces (the same shape, as booleans keep a face they do not cut)."""
        if self._own is None:
            self._own = TopTools_IndexedMapOfShape()
            for f in self._faces:
                self._own.Add(f)
        return self._own.Contains(face)

    def _plane_may_hold(self, face: TopoDS_Face, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Some planar input face near the box lo..hi has a parallel plane within tol of a vertex of the face
        (every input face _coplanar finds has)."""
        exp = TopExp_Explorer(face, TopAbs_VERTEX)
        if not exp.More():
            return True
        p = np.array(BRep_Tool.Pnt_s(TopoDS.Vertex_s(exp.Current())).Coord())
        normal = _plane_of(face)[1]
        for k in self._near.faces_meeting(lo, hi):
            plane = self._plane(int(k))
            if plane is not None and abs(float(plane[1] @ normal)) >= self._cos_tol:
                if abs(float((p - plane[0][0]) @ plane[1])) <= self._tol:
                    return True
        return False

    def _near_curved(self, loops: list[np.ndarray]) -> bool:
        """Some non-planar input face's box meets the box of these boundary points."""
        pts = np.vstack(loops)
        return any(self._plane(int(k)) is None for k in self._near.faces_meeting(pts.min(axis=0), pts.max(axis=0)))

    def _grid_on_input(self, face: TopoDS_Face) -> bool:
        """Every point of a (u, v) grid inside the face is within tol of the input's boundary."""
        for n in (GRID, FINE_GRID):
            pts = _grid_points(face, n)
            if len(pts):
                among = self._near.faces_meeting(pts.min(axis=0), pts.max(axis=0))
                return all(self._near.near(p, among) for p in pts)
        return False  # no point inside it at all: judged as cut, as a face nothing can be said about


def _grid_points(face: TopoDS_Face, n: int) -> np.ndarray:
    """Points (m, 3) of the face at the centres of an n x n grid over its (u, v) bounds, those inside it."""
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    g = (np.arange(n) + 0.5) / n
    fclass = BRepTopAdaptor_FClass2d(face, 1e-9)
    surf = BRepAdaptor_Surface(face)
    out = []
    for u in u0 + g * (u1 - u0):
        for v in v0 + g * (v1 - v0):
            if fclass.Perform(gp_Pnt2d(float(u), float(v))) == TopAbs_IN:
                out.append(surf.Value(float(u), float(v)).Coord())
    return np.array(out, dtype=float).reshape(-1, 3)


def _face_box(face: TopoDS_Face) -> tuple[np.ndarray, np.ndarray]:
    """The face's bounding box (lo, hi), mm, from its geometry (no triangulation)."""
    box = Bnd_Box()
    BRepBndLib.Add_s(face, box, False)
    b = np.array(box.Get(), dtype=float)
    return b[:3], b[3:]


def _onto_surface(face: TopoDS_Face, points: np.ndarray) -> np.ndarray:
    """The nearest points (n, 3) of the face's surface; a point the projection finds nothing for stays."""
    proj = GeomAPI_ProjectPointOnSurf()
    proj.Init(BRep_Tool.Surface_s(face), *BRepTools.UVBounds_s(face))
    out = points.copy()
    for k, p in enumerate(points):
        proj.Perform(gp_Pnt(*map(float, p)))
        if proj.IsDone() and proj.NbPoints() > 0:
            out[k] = proj.NearestPoint().Coord()
    return out


def points_on_input(
    surface: InputSurface, faces: list[TopoDS_Face], face_of: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """Per point (n, 3): True where it lies on the input's surface; face_of (n,) is each point's index into
    faces (its own face).  Only the faces that hold points are asked."""
    face_of = np.asarray(face_of, dtype=np.int64)
    out = np.zeros(len(face_of), dtype=bool)
    for k in np.unique(face_of).tolist():
        sel = face_of == k
        out[sel] = surface.on_input_at(faces[k], points[sel])
    return out
