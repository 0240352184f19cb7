"""Fabrication checks of the paper's Section 5.3 on realized parts (all lengths in mm, angles in degrees).

* islands:    a part that came out as several solids; all but its largest are merged into the
              part they touch most (by contact area);
* dihedral:   the interior angle between two adjacent cut (contact) faces of one part, >= 18 deg;
* thin walls: ray thickness from surface samples inward, counted where the wall hit is nearly
              antiparallel (a real wall, not a wedge or corner), >= 2 % of the bbox diagonal.
Mutual intersections are the tiling check's pairwise overlaps; self-intersections are BRepCheck's.
"""
from __future__ import annotations

import math

import build123d as bd
import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_Plane
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from core.realize.topology import raw_faces


def face_sample(face: bd.Face) -> tuple[np.ndarray, float] | None:
    """A point inside the face (centroid of its largest mesh triangle) and the face area."""
    verts, tris = face.tessellate(1e-3 * max(face.bounding_box().diagonal, 1e-9))
    if not tris:
        return None
    v = np.array([tuple(p) for p in verts])
    t = np.array(tris)
    a = 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1)
    k = int(np.argmax(a))
    return v[t[k]].mean(axis=0), float(face.area)


def cut_faces(part: bd.Shape, surface: bd.Shape, tol: float) -> list[bool]:
    """For each face of `part`: True when it is a cut (interface) face, i.e. off the shape's surface."""
    out = []
    for f in part.faces():
        s = face_sample(f)
        out.append(bool(s is not None and surface.distance_to(bd.Vector(*s[0])) > tol))
    return out


def plane_key_faces(part: bd.Shape, planes: list[tuple[np.ndarray, float]], tol: float) -> list[bool]:
    """For each face of `part`: True when it is planar and lies on one of `planes` (n, d: n.x = d).

    The cut faces of a realized part are exactly those on a primitive's plane; testing planes is
    much cheaper than sampling distances to the shape's surface.
    """
    faces = raw_faces(part)
    if not planes:
        return [False] * len(faces)
    m = np.array([q[0] for q in planes])
    e = np.array([q[1] for q in planes])
    out = []
    for f in faces:
        ad = BRepAdaptor_Surface(f)
        if ad.GetType() != GeomAbs_Plane:
            out.append(False)
            continue
        pl = ad.Plane()
        d, o = pl.Axis().Direction(), pl.Location()
        n = np.array([d.X(), d.Y(), d.Z()])
        p = np.array([o.X(), o.Y(), o.Z()])
        out.append(bool(np.any((np.abs(np.abs(m @ n) - 1) < 1e-9) & (np.abs(m @ p - e) <= tol))))
    return out


def contact_area(a: bd.Shape, b: bd.Shape, tol: float) -> float:
    """Area (mm^2) of a's faces that lie on b's boundary (sampled once per face)."""
    shell = bd.Compound(b.faces())
    total = 0.0
    for f in a.faces():
        s = face_sample(f)
        if s is not None and shell.distance_to(bd.Vector(*s[0])) <= tol:
            total += s[1]
    return total


def _plane_normal(face) -> np.ndarray | None:
    ad = BRepAdaptor_Surface(face)
    if ad.GetType() != GeomAbs_Plane:
        return None
    d = ad.Plane().Axis().Direction()
    n = np.array([d.X(), d.Y(), d.Z()])
    return -n if face.Orientation() == TopAbs_REVERSED else n


def interior_angle(faces: list, ks: list[int], edge, t: np.ndarray) -> float | None:
    """Interior angle (deg, 0..360) of the part at an edge between the planar faces faces[ks[0]] and
    faces[ks[1]]; t is the edge's unit tangent where it is measured.  None if a face is not planar.

    Inside each face, w = n x t (outward normal n, edge tangent t as the face orients it) points
    into the face; the edge is convex when w1 . n2 < 0, and the angle is acos(w1.w2) (convex) or
    360 - that (reflex).
    """
    ws, ns = [], []
    for k in ks:
        face = TopoDS.Face_s(faces[k])
        n = _plane_normal(face)
        oe = _edge_in_face(face, edge)
        if n is None or oe is None:
            return None
        ws.append(np.cross(n, -t if oe.Orientation() == TopAbs_REVERSED else t))
        ns.append(n)
    ang = math.degrees(math.acos(float(np.clip(ws[0] @ ws[1], -1, 1))))
    return 360.0 - ang if ws[0] @ ns[1] > 0 else ang


def _edge_in_face(face, edge):
    exp = TopExp_Explorer(face, TopAbs_EDGE)
    while exp.More():
        if exp.Current().IsSame(edge):
            return exp.Current()
        exp.Next()
    return None


def small_dihedrals(part: bd.Shape, is_cut: list[bool], min_deg: float) -> list[dict]:
    """Edges where two planar cut faces of `part` meet at an interior angle (see interior_angle)
    below min_deg."""
    faces = raw_faces(part)
    fmap = TopTools_IndexedMapOfShape()
    for f in faces:
        fmap.Add(f)
    # outward plane normals once per face; an interior angle below min_deg needs n1.n2 < -cos(min_deg)
    normals = [(_plane_normal(TopoDS.Face_s(f)) if is_cut[k] else None) for k, f in enumerate(faces)]
    limit = -math.cos(math.radians(min(min_deg, 180.0))) if min_deg < 180.0 else 2.0
    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(part.wrapped, TopAbs_EDGE, TopAbs_FACE, emap)
    # only edges of cut faces can qualify: walk those (mesh-made parts have thousands of other edges)
    cut_edges = TopTools_IndexedMapOfShape()
    for k, f in enumerate(faces):
        if is_cut[k]:
            TopExp.MapShapes_s(f, TopAbs_EDGE, cut_edges)
    out = []
    for c_i in range(1, cut_edges.Extent() + 1):
        e_i = emap.FindIndex(cut_edges.FindKey(c_i))
        if e_i <= 0:
            continue
        edge = TopoDS.Edge_s(emap.FindKey(e_i))
        anc = list(emap.FindFromIndex(e_i))
        if len(anc) != 2:
            continue
        ks = [fmap.FindIndex(fa) - 1 for fa in anc]
        if min(ks) < 0 or not (is_cut[ks[0]] and is_cut[ks[1]]):
            continue
        n0, n1 = normals[ks[0]], normals[ks[1]]
        if n0 is None or n1 is None or (min_deg < 180.0 and float(n0 @ n1) > limit):
            continue
        curve = BRepAdaptor_Curve(edge)
        mid = 0.5 * (curve.FirstParameter() + curve.LastParameter())
        p, tv = curve.Value(mid), curve.DN(mid, 1)
        t = np.array([tv.X(), tv.Y(), tv.Z()])
        ang = interior_angle(faces, ks, edge, t / np.linalg.norm(t))
        if ang is not None and ang < min_deg:
            out.append({"point": [p.X(), p.Y(), p.Z()], "angle_deg": ang})
    return out


def min_dihedral(part: bd.Shape, is_cut: list[bool]) -> float:
    """The smallest interior angle (deg) between adjacent planar cut faces (360 if none)."""
    found = small_dihedrals(part, is_cut, 360.0)
    return min((d["angle_deg"] for d in found), default=360.0)


def _ray_hits(orig: np.ndarray, dirs: np.ndarray, tri: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit distance (inf if none) and triangle index per ray (Moller-Trumbore, numpy)."""
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    best = np.full(len(orig), np.inf)
    which = np.full(len(orig), -1)
    for s in range(0, len(orig), 64):
        o, d = orig[s:s + 64, None, :], dirs[s:s + 64, None, :]
        p = np.cross(d, e2[None])
        det = np.einsum("rtk,tk->rt", p, e1)
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - v0[None]
        u = np.einsum("rtk,rtk->rt", tv, p) * inv
        q = np.cross(tv, e1[None])
        v = np.einsum("rtk,rtk->rt", np.broadcast_to(d, q.shape), q) * inv
        t = np.einsum("tk,rtk->rt", e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > eps)
        t = np.where(hit, t, np.inf)
        k = np.argmin(t, axis=1)
        best[s:s + 64] = t[np.arange(len(k)), k]
        which[s:s + 64] = np.where(np.isfinite(best[s:s + 64]), k, -1)
    return best, which


def thin_walls(part: bd.Shape, tau: float, n_samples: int = 200, seed: int = 0, mesh=None,
               cut_faces: list[bool] | None = None) -> dict:
    """Ray thickness of a part: min over samples where the opposite wall is nearly parallel (mm).

    mesh: optional motion_check.PartMesh of the part, to reuse its tessellation.
    cut_faces: with mesh, per face of the part whether it is a cut face; then a thin sample whose two
        walls both lie on the input's surface is the input's own thinness (a cow's leg: no split can
        thicken it), counted apart from walls the cut made ("thin_cut_samples", "min_cut_thickness").
        Without it every thin sample counts as made by the cut."""
    on_cut = None
    if mesh is not None:
        v, t = mesh.vertices, mesh.triangles
        if cut_faces is not None:
            on_cut = np.asarray(cut_faces, dtype=bool)[mesh.face_ids]
    else:
        verts, tris = part.tessellate(0.05 * tau, 0.3)
        v = np.array([tuple(p) for p in verts])
        t = np.array(tris)
    tri = v[t]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(nrm, axis=1)
    keep = area > 0
    tri, nrm, area = tri[keep], nrm[keep], area[keep]
    on_cut = np.ones(len(tri), dtype=bool) if on_cut is None else on_cut[keep]
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(tri), size=n_samples, replace=True, p=area / area.sum())
    # uniform points inside the picked triangles (reflect the square's far half)
    r = rng.random((n_samples, 2))
    flip = r.sum(axis=1) > 1
    r[flip] = 1 - r[flip]
    tp = tri[pick]
    orig = tp[:, 0] + r[:, :1] * (tp[:, 1] - tp[:, 0]) + r[:, 1:] * (tp[:, 2] - tp[:, 0])
    dirs = -nrm[pick]
    dist, hit = _ray_hits(orig, dirs, tri, 1e-6 * tau)
    wall = (hit >= 0) & (np.einsum("rk,rk->r", nrm[np.maximum(hit, 0)], nrm[pick]) < -0.9)
    d = np.where(wall, dist, np.inf)
    by_cut = on_cut[pick] | on_cut[np.maximum(hit, 0)]
    d_cut = np.where(by_cut, d, np.inf)
    k, kc = int(np.argmin(d)), int(np.argmin(d_cut))
    m, mc = float(d[k]), float(d_cut[kc])
    return {"min_thickness": m if np.isfinite(m) else None, "samples": int(len(pick)),
            "thin_samples": int(np.sum(d < tau)), "where": orig[k].tolist() if np.isfinite(m) else None,
            "thin_cut_samples": int(np.sum(d_cut < tau)), "thin_input_samples": int(np.sum((d < tau) & ~by_cut)),
            "min_cut_thickness": mc if np.isfinite(mc) else None,
            "where_cut": orig[kc].tolist() if np.isfinite(mc) else None}
