"""Geometric probes on raw OCCT shapes for the fabrication checks (lengths in mm).

* face_samples:     points on a face (inside it, on its exact surface) with outward unit normals;
* RayCaster:        first hit of a ray with a list of faces (OCCT's IntCurvesFace);
* BoundaryDistance: is a point within a tolerance of a shape's boundary (bounding boxes, then
                    BRepExtrema per face);
* SolidClassifier:  point-in-solid classification (BRepClass3d), loaded once per solid.
None of them knows about parts, cuts or tools: the rules live in core.fabrication.cnc3.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepGProp import BRepGProp
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.Bnd import Bnd_Box
from OCP.GProp import GProp_GProps
from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Line, GeomAbs_Plane
from OCP.IntCurvesFace import IntCurvesFace_Intersector
from OCP.TopAbs import TopAbs_EDGE, TopAbs_IN, TopAbs_ON, TopAbs_OUT, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Dir, gp_Lin, gp_Pnt, gp_Pnt2d, gp_Vec


def bbox_diagonal(shape: TopoDS_Shape) -> float:
    """Diagonal (mm) of the shape's exact bounding box."""
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    x0, y0, z0, x1, y1, z1 = box.Get()
    return float(math.dist((x0, y0, z0), (x1, y1, z1)))


def face_area(face: TopoDS_Face) -> float:
    """Area of the face (mm^2)."""
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    return float(props.Mass())


def outward_normal(surf: BRepAdaptor_Surface, face: TopoDS_Face, u: float, v: float) -> np.ndarray | None:
    """Outward unit normal of `face` at (u, v) (the surface normal, flipped for reversed faces), or
    None where the surface is degenerate (a cone's apex)."""
    p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    surf.D1(u, v, p, du, dv)
    n = du.Crossed(dv)
    if n.Magnitude() < 1e-12:
        return None
    n.Normalize()
    out = np.array([n.X(), n.Y(), n.Z()])
    return -out if face.Orientation() == TopAbs_REVERSED else out


def concave_curvature(face: TopoDS_Face, u: float, v: float) -> float:
    """The largest curvature (1/mm) of the face at (u, v) that bends towards its outward normal
    (the material on the convex side of the surface, as in a hole); 0 where there is none."""
    props = BRepLProp_SLProps(BRepAdaptor_Surface(face), u, v, 2, 1e-9)
    if not props.IsCurvatureDefined():
        return 0.0
    # OCCT's curvature is positive where the surface bends towards its own normal (Du x Dv)
    sign = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    return max(0.0, sign * props.MaxCurvature(), sign * props.MinCurvature())


@dataclass
class FaceSamples:
    """Sample points of one face: on its exact surface and inside its boundary.

    points, normals: (n, 3) positions (mm) and outward unit normals;
    uv:              (n, 2) surface parameters of the points;
    interior:        (n,) True for centroids of the sub-triangles, False for mesh vertices pulled
                     slightly inside (those lie close to the face's edges).
    """

    points: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    interior: np.ndarray


def mesh_shape(shape: TopoDS_Shape, deflection: float) -> None:
    """Triangulate every face of the shape (stored on the faces) with the given chord error (mm)."""
    BRepMesh_IncrementalMesh(shape, deflection, False, 0.3, False)


def _uv_triangles(face: TopoDS_Face) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(uv nodes, 3D nodes, triangles) of the face's triangulation, or None without one."""
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    if tri is None or tri.NbTriangles() == 0 or not tri.HasUVNodes():
        return None
    trsf = loc.Transformation()
    uv = np.array([(q.X(), q.Y()) for q in (tri.UVNode(i) for i in range(1, tri.NbNodes() + 1))])
    xyz = np.array(
        [(q.X(), q.Y(), q.Z()) for q in (tri.Node(i).Transformed(trsf) for i in range(1, tri.NbNodes() + 1))]
    )
    tris = np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)], dtype=int) - 1
    return uv, xyz, tris


@functools.lru_cache(maxsize=64)
def _sub_centroids(n: int) -> np.ndarray:
    """Barycentric coordinates (m, 3) of the centroids of the n^2 sub-triangles of a triangle split n
    times along each side (cached: a face asks for the same few n once per triangle; read-only)."""
    out = []
    for i in range(n):
        for j in range(n - i):
            out.append(((i + 1 / 3) / n, (j + 1 / 3) / n))
            if i + j <= n - 2:
                out.append(((i + 2 / 3) / n, (j + 2 / 3) / n))
    b = np.array(out)
    b = np.column_stack([1 - b.sum(axis=1), b])
    b.setflags(write=False)
    return b


def _triangle_samples(uv: np.ndarray, tris: np.ndarray, splits: np.ndarray) -> np.ndarray:
    """uv points (m, 2) of the sub-triangle centroids of every triangle (tris (t, 3) into uv), triangle
    k split splits[k] times, in triangle order: all triangles of one split count at once."""
    chunks, owner = [], []
    for n in np.unique(splits):
        ks = np.nonzero(splits == n)[0]
        bary = _sub_centroids(int(n))
        chunks.append(np.matmul(bary[None], uv[tris[ks]]).reshape(-1, 2))
        owner.append(np.repeat(ks, len(bary)))
    # a stable sort by triangle restores the order of one triangle at a time
    order = np.argsort(np.concatenate(owner), kind="stable")
    return np.vstack(chunks)[order]


def straight_boundary(face: TopoDS_Face) -> bool:
    """Is every edge of the face a straight line in its (u, v) domain (a polygon: planar faces cut by planes,
    cylinder patches between seams and circles)?  Then its triangulation covers that domain exactly, and
    every point inside one of its triangles is inside the face: face_samples skips the 2D classifier."""
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    while exp.More():
        if BRepAdaptor_Curve2d(TopoDS.Edge_s(exp.Current()), face).GetType() != GeomAbs_Line:
            return False
        exp.Next()
    return True


def face_samples(face: TopoDS_Face, spacing: float, max_samples: int = 150, pull: float = 0.02) -> FaceSamples:
    """Points of the face about `spacing` mm apart (at most about max_samples): the centroids of its
    mesh triangles split into sub-triangles no longer than `spacing`, and each mesh vertex moved
    `pull` of the way towards the centroid of a triangle it belongs to.  The shape must have been
    meshed (mesh_shape).  Points are evaluated on the exact surface in (u, v) and kept only where
    the face's own 2D classifier puts them inside (all of them where the face has a straight_boundary)."""
    mesh = _uv_triangles(face)
    uv_pts: list[np.ndarray] = []
    interior: list[np.ndarray] = []
    if mesh is not None:
        uv, xyz, tris = mesh
        edge = np.max(np.linalg.norm(xyz[tris] - xyz[np.roll(tris, 1, axis=1)], axis=2), axis=1)
        area = (
            0.5
            * np.linalg.norm(
                np.cross(xyz[tris[:, 1]] - xyz[tris[:, 0]], xyz[tris[:, 2]] - xyz[tris[:, 0]]), axis=1
            ).sum()
        )
        # a face too big for max_samples at this spacing gets a coarser one (about 2 samples per h^2)
        h = max(spacing, math.sqrt(2.0 * area / max_samples))
        splits = np.clip(np.ceil(edge / h).astype(int), 1, 30)
        inner_uv = _triangle_samples(uv, tris, splits)
        uv_pts.append(inner_uv)
        interior.append(np.ones(len(inner_uv), dtype=bool))
        # each mesh vertex, in order of first use, pulled towards the first triangle that uses it
        _, first = np.unique(tris.ravel(), return_index=True)
        first = np.sort(first)
        k, t = tris.ravel()[first], tris[first // 3]
        verts = uv[k] + pull * (uv[t].mean(axis=1) - uv[k])
        uv_pts.append(verts)
        interior.append(np.zeros(len(verts), dtype=bool))
    else:
        # no triangulation (a face OCCT could not mesh): a parameter grid instead
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        g = np.linspace(0.02, 0.98, 12)
        uu, vv = np.meshgrid(u0 + g * (u1 - u0), v0 + g * (v1 - v0))
        uv_pts.append(np.column_stack([uu.ravel(), vv.ravel()]))
        interior.append(np.ones(uu.size, dtype=bool))
    cand, inner = np.vstack(uv_pts), np.concatenate(interior)
    if len(cand) > max_samples:
        # finely meshed curved faces: an even subset (the mesh order runs across the face)
        pick = np.linspace(0, len(cand) - 1, max_samples).astype(int)
        cand, inner = cand[pick], inner[pick]
    if mesh is None or not straight_boundary(face):
        fclass = BRepTopAdaptor_FClass2d(face, 1e-9)
        keep = np.array([fclass.Perform(gp_Pnt2d(float(u), float(v))) != TopAbs_OUT for u, v in cand], dtype=bool)
        cand, inner = cand[keep], inner[keep]
    pts, nrm = _evaluate(face, cand)
    ok = np.isfinite(nrm).all(axis=1)
    return FaceSamples(pts[ok], nrm[ok], cand[ok], inner[ok])


def _evaluate(face: TopoDS_Face, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and outward unit normals of the face at parameters uv (n, 2); nan normals where the
    surface is degenerate.  Planes and cylinders in closed form, other surfaces through OCCT."""
    surf = BRepAdaptor_Surface(face)
    sign = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    kind = surf.GetType()
    if kind in (GeomAbs_Plane, GeomAbs_Cylinder):
        ax3 = surf.Plane().Position() if kind == GeomAbs_Plane else surf.Cylinder().Position()
        o, x, y = (np.array(v.Coord()) for v in (ax3.Location(), ax3.XDirection(), ax3.YDirection()))
        z = np.cross(x, y)  # Du x Dv of the parametrisation, also for an indirect frame
        u, v = uv[:, :1], uv[:, 1:]
        if kind == GeomAbs_Plane:
            return o + u * x + v * y, np.repeat(sign * z[None], len(uv), axis=0)
        radial = np.cos(u) * x + np.sin(u) * y
        # Du x Dv = r (-sin u x + cos u y) x z = r radial (x, y, z direct); -r radial for an indirect frame
        ax = np.array(ax3.Direction().Coord())
        s2 = sign * (1.0 if z @ ax > 0 else -1.0)
        return o + surf.Cylinder().Radius() * radial + v * ax, s2 * radial
    pts = np.empty((len(uv), 3))
    nrm = np.full((len(uv), 3), np.nan)
    for k, (u, v) in enumerate(uv):
        pts[k] = surf.Value(float(u), float(v)).Coord()
        n = outward_normal(surf, face, float(u), float(v))
        if n is not None:
            nrm[k] = n
    return pts, nrm


def _face_boxes(faces: list[TopoDS_Face], pad: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact bounding boxes (lo, hi: (n, 3)) of the faces, grown by pad (mm)."""
    boxes = []
    for f in faces:
        box = Bnd_Box()
        BRepBndLib.AddOptimal_s(f, box, False, False)
        boxes.append(box.Get())
    b = np.array(boxes, dtype=float).reshape(-1, 6)
    return b[:, :3] - pad, b[:, 3:] + pad


def _planes(faces: list[TopoDS_Face]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per face its plane n . x = c (n unit; zeros for faces that are not planar) and whether it is planar."""
    n = np.zeros((len(faces), 3))
    c = np.zeros(len(faces))
    planar = np.zeros(len(faces), dtype=bool)
    for k, f in enumerate(faces):
        a = BRepAdaptor_Surface(f)
        if a.GetType() == GeomAbs_Plane:
            pl = a.Plane()
            n[k] = pl.Axis().Direction().Coord()
            c[k] = n[k] @ np.array(pl.Location().Coord())
            planar[k] = True
    return n, c, planar


class RayCaster:
    """First intersection of rays with a list of faces (OCCT IntCurvesFace, one intersector per
    face), tried nearest first and only where the ray can meet the face: a planar face where the
    ray crosses its plane inside the face's bounding box, any other face where the ray crosses its
    bounding box."""

    def __init__(self, faces: list[TopoDS_Face], length: float, tol: float):
        """length: how far (mm) a ray is followed, at least the shape's size; tol: intersection
        tolerance (mm), far below the offsets the callers start their rays with."""
        self._faces = faces
        self._ix: dict[int, IntCurvesFace_Intersector] = {}
        self._lo, self._hi = _face_boxes(faces, tol)
        self._length, self._tol = length, tol
        self._n, self._c, self._planar = _planes(faces)
        self._flat, self._curved = np.flatnonzero(self._planar), np.flatnonzero(~self._planar)

    def hits(self, origins: np.ndarray, direction: np.ndarray) -> Iterator[tuple[float, int] | None]:
        """For each origin (n, 3) in turn, the (distance, face index) of the nearest hit at a positive
        distance along `direction`, or None.  Lazy: a caller may stop at the first answer it needs."""
        d = direction / np.linalg.norm(direction)
        o = np.asarray(origins, dtype=float)
        crossed = np.zeros((len(o), len(self._faces)), dtype=bool)
        t_near = np.zeros(crossed.shape)
        # each test only on the faces it is for (a planar face's answer is its plane's, any other's its box's)
        # and only on the faces whose boxes meet the box the rays sweep: per ray and face the same arithmetic
        # as on all faces, on a fraction of the elements (the others are crossed by no ray)
        swept = self._swept(o, d)
        curved, flat = self._curved[swept[self._curved]], self._flat[swept[self._flat]]
        crossed[:, curved], t_near[:, curved] = self._box_crossings(o, d, curved)
        crossed[:, flat], t_near[:, flat] = self._plane_crossings(o, d, flat)
        # per ray its candidate faces nearest first, for all rays at once (a stable sort: equal
        # distances keep face order); the candidates come first, so only as many columns as the most
        counts = crossed.sum(axis=1).tolist()
        order = np.argsort(np.where(crossed, t_near, np.inf), axis=1, kind="stable")[:, : max(counts, default=0)]
        # plain lists, converted once: the per-ray loop below is Python, numpy indexing there costs more
        order_rows = order.tolist()
        t_rows = np.take_along_axis(t_near, order, axis=1).tolist()
        starts = o.tolist()
        d_dir = gp_Dir(*d.tolist())
        for r, n in enumerate(counts):
            if not n:
                yield None
                continue
            yield self._nearest(starts[r], d_dir, order_rows[r][:n], t_rows[r][:n])

    def _swept(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Per face: does its box meet the box of the rays' segments (origin to origin + length d), grown by
        a thousandth of the length so that rounding in the crossing tests cannot reach past it?"""
        if not len(o):
            return np.zeros(len(self._faces), dtype=bool)
        ends = o + self._length * d
        pad = 1e-3 * self._length + self._tol
        lo = np.minimum(o.min(axis=0), ends.min(axis=0)) - pad
        hi = np.maximum(o.max(axis=0), ends.max(axis=0)) + pad
        return np.all((self._lo <= hi) & (lo <= self._hi), axis=1)

    def _box_crossings(self, o: np.ndarray, d: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(crossed, t_near), (rays, len(faces)): does the ray from each origin along d cross the face's box
        within the caster's length, and where it enters the box."""
        lo, hi, o3 = self._lo[faces][None], self._hi[faces][None], o[:, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (lo - o3) / d, (hi - o3) / d
        # an axis the ray runs parallel to: all or nothing, by where the origin is
        flat = np.abs(d) < 1e-300
        inside = (lo <= o3) & (o3 <= hi)
        t_near = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(t0, t1)).max(axis=2)
        t_far = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(t0, t1)).min(axis=2)
        return (t_far >= np.maximum(t_near, 0.0)) & (t_near <= self._length), t_near

    def _plane_crossings(self, o: np.ndarray, d: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(crossed, t), (rays, len(faces)) for planar faces: does the ray cross the face's plane within the
        caster's length at a point in the face's box, and at what distance."""
        # the products over all faces, as the caster always made them, then the planar faces' columns
        rate = (self._n @ d)[faces]
        lo, hi = self._lo[faces][None], self._hi[faces][None]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_pl = (self._c[faces][None] - (o @ self._n.T)[:, faces]) / rate[None]
            q = o[:, None, :] + t_pl[:, :, None] * d  # nan where the ray is parallel to the plane: not in the box
        in_box = np.all((lo <= q) & (q <= hi), axis=2)
        return (np.abs(rate)[None] > 1e-12) & (t_pl >= 0.0) & (t_pl <= self._length) & in_box, t_pl

    def _nearest(self, origin: list[float], d: gp_Dir, order: list[int], t_near: list[float]):
        """The nearest hit along the line from origin (x, y, z), trying faces `order` (with their distances
        t_near) nearest first and stopping once the next face lies beyond the best hit."""
        line = gp_Lin(gp_Pnt(*origin), d)
        best: tuple[float, int] | None = None
        for k, t in zip(order, t_near):
            if best is not None and t > best[0]:
                break
            ix = self._ix.get(k)
            if ix is None:
                ix = self._ix[k] = IntCurvesFace_Intersector(self._faces[k], self._tol)
            ix.Perform(line, 0.0, self._length)
            if not ix.IsDone():
                raise RuntimeError(f"OCCT ray intersection failed on face {k}")
            for i in range(1, ix.NbPnt() + 1):
                w = ix.WParameter(i)
                # a point ON the face's boundary (within tol) is a ray grazing an edge along a wall,
                # not a face in the way: material the ray enters there has a face it crosses inside
                if w >= 0 and ix.State(i) != TopAbs_ON and (best is None or w < best[0]):
                    best = (float(w), k)
        return best


class BoundaryDistance:
    """Is a point within `tol` of a shape's boundary (any of its faces)?  Faces are screened by
    their bounding boxes and, for planar ones, by the distance to their plane; BRepExtrema decides
    on the few left (mesh-made shapes have thousands of faces)."""

    def __init__(self, faces: list[TopoDS_Face], tol: float):
        self._faces = faces
        self._tol = tol
        self._lo, self._hi = _face_boxes(faces, tol)
        self._n, self._c, self._planar = _planes(faces)
        self._classifiers: dict[int, tuple] = {}

    def _in_plane_face(self, k: int, point: np.ndarray) -> bool:
        """Planar face k: does the point (within tol of its plane) project inside the face?"""
        if k not in self._classifiers:
            ax3 = BRepAdaptor_Surface(self._faces[k]).Plane().Position()
            frame = tuple(np.array(v.Coord()) for v in (ax3.Location(), ax3.XDirection(), ax3.YDirection()))
            self._classifiers[k] = (frame, BRepTopAdaptor_FClass2d(self._faces[k], self._tol))
        (o, x, y), fclass = self._classifiers[k]
        return fclass.Perform(gp_Pnt2d(float((point - o) @ x), float((point - o) @ y))) != TopAbs_OUT

    def faces_meeting(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Indices of the faces whose (grown) boxes meet the box lo..hi: pass them to near() for
        points inside that box."""
        return np.nonzero(np.all((self._lo <= hi) & (lo <= self._hi), axis=1))[0]

    def near(self, point: np.ndarray, among: np.ndarray | None = None) -> bool:
        """True when some face of the shape (of the indices `among`, default all) is within tol of the point."""
        among = np.arange(len(self._faces)) if among is None else among
        lo, hi, n, c, planar = self._lo[among], self._hi[among], self._n[among], self._c[among], self._planar[among]
        ok = np.all((lo <= point) & (point <= hi), axis=1) & (~planar | (np.abs(n @ point - c) <= self._tol))
        cand = among[ok]
        if len(cand) == 0:
            return False
        # the common case, a point inside a planar face, without BRepExtrema (about 1 ms a call)
        if any(self._planar[k] and self._in_plane_face(int(k), point) for k in cand):
            return True
        vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, point))).Vertex()
        for k in cand:
            dist = BRepExtrema_DistShapeShape(vertex, self._faces[int(k)])
            if dist.IsDone() and dist.Value() <= self._tol:
                return True
        return False


class SolidClassifier:
    """Point-in-solid for many points of one solid: OCCT's classifier loaded once (its face explorer,
    boxes and tree), then one Perform per point, about 8x faster a point than a fresh
    BRepClass3d_SolidClassifier(solid, point, tol), whose constructor is this same Load followed by the
    same Perform (so the answers are the same)."""

    def __init__(self, solid: TopoDS_Shape):
        self._cls = BRepClass3d_SolidClassifier(solid)

    def inside(self, point: np.ndarray, tol: float) -> bool:
        """True when the point is strictly inside the solid (not on its boundary within tol)."""
        self._cls.Perform(gp_Pnt(*map(float, point)), tol)
        return self._cls.State() == TopAbs_IN
