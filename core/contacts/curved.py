"""Touching curved faces of different parts: found and reported, because the planar contact
model cannot use them (a round peg in a round hole, a ball in a socket or on a plane, a cylinder
lying on a plane).

A pair of faces (at least one not planar) of different parts is reported when they come within
`tol` mm of each other at a point where their outward normals are opposite.  Faces that only
share a boundary edge with equal or crossing normals (patches of one sphere cut into parts; a
cut face meeting the outer surface) are not contacts and are not reported.

Method (exact surfaces, sampled at mesh nodes): candidate pairs come from a bounding-box test and
a screen on sampled normals.  The mesh nodes of the curved face are projected onto the other
face: a node within `tol` with opposite normals proves an area contact.  Point and line
contacts (tangency) fall between nodes, so nodes that come near the other face with nearly
opposite normals seed an alternating projection between the two exact surfaces, which converges
to the closest pair of points; it is accepted when that pair is within `tol` with opposite normals.
(BRepExtrema_DistShapeShape did the same job but took about a second per pair of torus patches
that share an edge.)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Sphere, GeomAbs_Torus
from OCP.TopAbs import TopAbs_IN, TopAbs_ON, TopAbs_REVERSED
from OCP.TopLoc import TopLoc_Location
from OCP.gp import gp_Pnt, gp_Pnt2d

from core.contacts.faces import FaceTable, surface_type_name

# normals within ~1e-3 rad of opposite count as opposite at a contact point
_OPPOSITE_COS = -1.0 + 5e-7
_OPPOSITE_ANGLE = float(np.arccos(-_OPPOSITE_COS))
# nodes whose normal is within this angle (rad) of opposite seed a tangency search
_SEED_ANGLE = 0.6


class _Probe:
    """Exact geometry of one face: projection, normals, inside test, sample nodes."""

    def __init__(self, table: FaceTable, k: int, mesh_deflection: float) -> None:
        self.face = table.faces[k]
        self.planar = bool(table.planar[k])
        self.flip = -1.0 if self.face.Orientation() == TopAbs_REVERSED else 1.0
        self.deflection = mesh_deflection
        if self.planar:
            self.n, self.o = table.normal[k], table.origin[k]
        else:
            self.surface = BRep_Tool.Surface_s(self.face)
            self.adaptor = BRepAdaptor_Surface(self.face)
            self._projector = GeomAPI_ProjectPointOnSurf()
        self._nodes: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def normal_uv(self, u: float, v: float) -> np.ndarray | None:
        props = BRepLProp_SLProps(self.adaptor, u, v, 1, 1e-12)
        if not props.IsNormalDefined():
            return None
        d = props.Normal()
        return self.flip * np.array([d.X(), d.Y(), d.Z()])

    def project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray | None] | None:
        """Closest point of the (untrimmed) surface to p and the outward normal there."""
        if self.planar:
            return p - float(self.n @ (p - self.o)) * self.n, self.n
        self._projector.Init(gp_Pnt(*p), self.surface)
        if not self._projector.IsDone() or self._projector.NbPoints() == 0:
            return None
        u, v = self._projector.LowerDistanceParameters()
        q = self._projector.NearestPoint()
        return np.array([q.X(), q.Y(), q.Z()]), self.normal_uv(u, v)

    def inside(self, p: np.ndarray, tol: float) -> bool:
        state = BRepClass_FaceClassifier(self.face, gp_Pnt(*p), tol).State()
        return state in (TopAbs_IN, TopAbs_ON)

    def derivatives(self, u: float, v: float):
        """S, S_u, S_v, S_uu, S_uv, S_vv of the surface at (u, v), as arrays (curved faces)."""
        props = BRepLProp_SLProps(self.adaptor, u, v, 2, 1e-12)
        vec = lambda g: np.array([g.X(), g.Y(), g.Z()])  # noqa: E731
        return (
            vec(props.Value()),
            vec(props.D1U()),
            vec(props.D1V()),
            vec(props.D2U()),
            vec(props.DUV()),
            vec(props.D2V()),
        )

    def nodes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mesh nodes of a curved face (mm), their (u, v) and the exact outward normals (NaN if undefined)."""
        if self._nodes is not None:
            return self._nodes
        BRepMesh_IncrementalMesh(self.face, self.deflection, False, 0.35, False)
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(self.face, loc)
        pts, nor, uvs = [], [], []
        if tri is not None and tri.HasUVNodes():  # mesh nodes
            trsf = loc.Transformation()
            for i in range(1, tri.NbNodes() + 1):
                p = tri.Node(i).Transformed(trsf)
                uv = tri.UVNode(i)
                pts.append((p.X(), p.Y(), p.Z()))
                uvs.append((uv.X(), uv.Y()))
                n = self.normal_uv(uv.X(), uv.Y())
                nor.append(n if n is not None else (np.nan, np.nan, np.nan))
        # plus a UV grid inside the face: a mesh of a cylinder has nodes on its end circles only,
        # and a tangency search seeded there stays on the boundary
        umin, umax, vmin, vmax = BRepTools.UVBounds_s(self.face)
        for u in np.linspace(umin, umax, 9)[1:-1]:
            for v in np.linspace(vmin, vmax, 9)[1:-1]:
                state = BRepClass_FaceClassifier(self.face, gp_Pnt2d(u, v), 1e-9).State()
                n = self.normal_uv(u, v)
                if state == TopAbs_IN and n is not None:
                    q = self.adaptor.Value(u, v)
                    pts.append((q.X(), q.Y(), q.Z()))
                    uvs.append((u, v))
                    nor.append(n)
        self._nodes = (
            np.array(pts, dtype=float).reshape(-1, 3),
            np.array(uvs, dtype=float).reshape(-1, 2),
            np.array(nor, dtype=float).reshape(-1, 3),
        )
        return self._nodes


def _closest_pair(pa: _Probe, pb: _Probe, uv: np.ndarray, steps: int = 40):
    """Newton on face a's parameters for the point nearest to face b (a tangency), from a seed.

    Minimises the height h(u, v) = n_b . (S(u, v) - q) over face b's surface (q the projection,
    n_b its normal); least squares steps handle directions along which h is flat (a cylinder's
    axis).  Returns (p on a, q on b, n_a, n_b) or None.
    """
    umin, umax, vmin, vmax = BRepTools.UVBounds_s(pa.face)
    span = np.array([umax - umin, vmax - vmin])
    u, v = float(uv[0]), float(uv[1])

    def gap_at(uu: float, vv: float) -> float:
        pt = pa.derivatives(uu, vv)[0]
        h = pb.project(pt)
        return np.inf if h is None else float(np.linalg.norm(pt - h[0]))

    current = gap_at(u, v)
    for _ in range(steps):
        s_, su, sv, suu, suv, svv = pa.derivatives(u, v)
        hit = pb.project(s_)
        if hit is None or hit[1] is None:
            return None
        nb = hit[1]
        grad = np.array([nb @ su, nb @ sv])
        hess = np.array([[nb @ suu, nb @ suv], [nb @ suv, nb @ svv]])
        step = -np.linalg.lstsq(hess, grad, rcond=1e-9)[0]
        step = np.clip(step, -0.25 * span, 0.25 * span)

        # b's own curvature is missing from the Hessian (two touching cylinders: the step is twice
        # too long): take the minimum of a parabola through alpha = 0, 1/2, 1, then backtrack
        def at(alpha: float) -> tuple[float, float, float]:
            uu = float(np.clip(u + alpha * step[0], umin, umax))
            vv = float(np.clip(v + alpha * step[1], vmin, vmax))
            return uu, vv, gap_at(uu, vv)

        f1, fh = at(1.0)[2], at(0.5)[2]
        a2 = 2.0 * f1 - 4.0 * fh + 2.0 * current
        b1 = f1 - current - a2
        alpha = float(np.clip(-b1 / (2.0 * a2), 0.05, 1.5)) if a2 > 0 else 1.0
        for _ in range(30):
            un, vn, trial = at(alpha)
            if trial < current:
                break
            alpha *= 0.5
        else:
            break
        moved = np.abs([un - u, vn - v])
        u, v, current = un, vn, trial
        if np.all(moved <= 1e-13 * np.maximum(span, 1.0)):
            break
    p = pa.derivatives(u, v)[0]
    hit = pb.project(p)
    if hit is None:
        return None
    return p, hit[0], pa.normal_uv(u, v), hit[1]


def _enters(solid_b, p: np.ndarray, n_a: np.ndarray, d: float, step: float) -> bool:
    """Does stepping from p (on face a) along a's outward normal, past the gap d, enter solid b?

    The physical meaning of "touching with opposite normals"; it also rejects normals that the
    surface evaluator gets wrong at singular points (a sphere's poles after a STEP round trip).
    """
    x = p + (d + step) * n_a
    return BRepClass3d_SolidClassifier(solid_b, gp_Pnt(*x), 0.01 * step).State() == TopAbs_IN


def _touch_point(
    pa: _Probe, pb: _Probe, box_b: np.ndarray, tol: float, solid_b=None, step: float = 0.0
) -> tuple[np.ndarray, float] | None:
    """A point where curved face a and face b are within tol with opposite normals, else None.

    With solid_b given, a candidate point must also pass `_enters` (step mm beyond the gap)."""
    pts, uvs, nor = pa.nodes()
    if len(pts) == 0:
        return None
    reach = tol + 4.0 * pa.deflection
    near = np.all(pts >= box_b[:3] - reach, axis=1) & np.all(pts <= box_b[3:] + reach, axis=1)
    near &= ~np.isnan(nor[:, 0])
    cand = np.flatnonzero(near)
    if pb.planar and len(cand):
        # projecting onto a plane is closed-form: drop, all at once, the nodes the loop would skip
        # (too far, or normals not nearly opposite); a torus part has ~90 nodes per planar face pair
        dist = np.abs((pts[cand] - pb.o) @ pb.n)
        cand = cand[(dist <= reach) & (nor[cand] @ pb.n <= -np.cos(_SEED_ANGLE))]
    seeds = []
    for k in cand.tolist():
        hit = pb.project(pts[k])
        if hit is None or hit[1] is None:
            continue
        q, nb = hit
        dist = float(np.linalg.norm(q - pts[k]))
        cos = float(nor[k] @ nb)
        if dist > reach or cos > -np.cos(_SEED_ANGLE):
            continue
        if dist <= tol and cos <= _OPPOSITE_COS and pb.inside(q, tol):
            if solid_b is None or _enters(solid_b, pts[k], nor[k], dist, step):
                return 0.5 * (pts[k] + q), dist
            continue
        seeds.append((dist, k))
    # tangency between nodes: refine from the nearest few seeds
    for dist, k in sorted(seeds)[:8]:
        res = _closest_pair(pa, pb, uvs[k])
        if res is None:
            continue
        p, q, na, nb = res
        d = float(np.linalg.norm(p - q))
        if (
            d <= tol
            and na is not None
            and nb is not None
            and float(na @ nb) <= _OPPOSITE_COS
            and pa.inside(p, tol)
            and pb.inside(q, tol)
            and (solid_b is None or _enters(solid_b, p, na, d, step))
        ):
            return 0.5 * (p + q), d
    return None


def _normal_samples(probe: _Probe, cache: dict, k: int) -> tuple[np.ndarray | None, float]:
    """Sampled outward normals of a face and the largest angle (rad) between neighbouring samples."""
    if k in cache:
        return cache[k]
    if probe.planar:
        cache[k] = (probe.n[None, :], 0.0)
        return cache[k]
    grid = 7
    umin, umax, vmin, vmax = BRepTools.UVBounds_s(probe.face)
    normals = np.full((grid, grid, 3), np.nan)
    for a, u in enumerate(np.linspace(umin, umax, grid)):
        for b, v in enumerate(np.linspace(vmin, vmax, grid)):
            n = probe.normal_uv(u, v)
            if n is not None:
                normals[a, b] = n
    good = ~np.isnan(normals[..., 0])
    if good.sum() < grid * grid // 2:
        cache[k] = (None, np.pi)  # too many singular samples: never screen this face out
        return cache[k]
    spacing = 0.0
    for du, dv in ((1, 0), (0, 1), (1, 1)):
        dots = np.einsum("abk,abk->ab", normals[: grid - du, : grid - dv], normals[du:, dv:])
        dots = dots[~np.isnan(dots)]
        if len(dots):
            spacing = max(spacing, float(np.arccos(np.clip(dots.min(), -1.0, 1.0))))
    cache[k] = (normals[good], spacing)
    return cache[k]


def _radial(ad: BRepAdaptor_Surface, p: np.ndarray) -> tuple[np.ndarray, tuple] | None:
    """For a sphere, cylinder or torus: the vector from the surface's core (centre, axis, tube
    circle) to p, and the surface's geometry (centre/axis point, axis, radii); None otherwise."""
    kind = ad.GetType()
    vec = lambda g: np.array([g.X(), g.Y(), g.Z()])  # noqa: E731
    if kind == GeomAbs_Sphere:
        g = ad.Sphere()
        c = vec(g.Location())
        return p - c, ("sphere", c, None, (g.Radius(),))
    if kind == GeomAbs_Cylinder:
        g = ad.Cylinder()
        o, d = vec(g.Axis().Location()), vec(g.Axis().Direction())
        return p - o - float((p - o) @ d) * d, ("cylinder", o, d, (g.Radius(),))
    if kind == GeomAbs_Torus:
        g = ad.Torus()
        o, d = vec(g.Axis().Location()), vec(g.Axis().Direction())
        q = p - o
        q_perp = q - float(q @ d) * d
        if np.linalg.norm(q_perp) == 0.0:
            return None
        return p - o - g.MajorRadius() * q_perp / np.linalg.norm(q_perp), (
            "torus",
            o,
            d,
            (g.MajorRadius(), g.MinorRadius()),
        )
    return None


def _cannot_touch(pa: _Probe, pb: _Probe, tol: float) -> bool:
    """Curved face a and face b cannot touch with opposite normals, by their surfaces alone
    (before sampling a's nodes, the costly part: ~1 ms per face)."""
    if pb.planar:
        return _plane_not_tangent(pa, pb, tol)
    return _one_surface_same_side(pa, pb, tol) or _spheres_not_tangent(pa, pb, tol)


def _plane_not_tangent(pa: _Probe, pb: _Probe, tol: float) -> bool:
    """A sphere or cylinder that no plane-parallel offset within tol of b's plane touches
    tangentially: a plane crossing it meets it at an angle, so no point pair within tol has
    opposite normals.  (The band, tol plus 1e-5 of the radius, keeps near-tangent cases: a plane
    cutting a sphere by depth h meets it at an angle of about sqrt(2 h / r), which is within the
    1e-3 rad of "opposite" only for h < 5e-7 r.)"""
    kind = pa.adaptor.GetType()
    vec = lambda g: np.array([g.X(), g.Y(), g.Z()])  # noqa: E731
    if kind == GeomAbs_Sphere:
        g = pa.adaptor.Sphere()
        r = g.Radius()
        return abs(abs(float(pb.n @ (vec(g.Location()) - pb.o))) - r) > tol + 1e-5 * r
    if kind == GeomAbs_Cylinder:
        g = pa.adaptor.Cylinder()
        r = g.Radius()
        d = vec(g.Axis().Direction())
        if abs(float(pb.n @ d)) > 2.0 * np.sin(_OPPOSITE_ANGLE):
            return True  # a plane tilted from the axis (by more than the opposite-normal angle) cuts it
        return abs(abs(float(pb.n @ (vec(g.Axis().Location()) - pb.o))) - r) > tol + 1e-5 * r
    return False


def _spheres_not_tangent(pa: _Probe, pb: _Probe, tol: float) -> bool:
    """Two spheres whose surfaces are nowhere tangent (centre distance away from r1 + r2 and from
    |r1 - r2| by more than tol plus 1e-5 of the larger radius).  Points of two spheres within tol
    with opposite normals need near-tangency: transversal spheres meet at an angle."""
    if pa.adaptor.GetType() != GeomAbs_Sphere or pb.adaptor.GetType() != GeomAbs_Sphere:
        return False
    ga, gb = pa.adaptor.Sphere(), pb.adaptor.Sphere()
    d = ga.Location().Distance(gb.Location())
    ra, rb = ga.Radius(), gb.Radius()
    band = tol + 1e-5 * max(ra, rb)
    return abs(d - (ra + rb)) > band and abs(d - abs(ra - rb)) > band


def _one_surface_same_side(pa: _Probe, pb: _Probe, tol: float) -> bool:
    """Are a and b patches of one sphere, cylinder or torus with outward normals on the same side?

    Then their outward normals agree wherever the patches come close, so they cannot touch with
    opposite normals (patches of one input surface cut into parts: most curved pairs of a part set).
    A ball in a socket of the same radius has the normals on opposite sides and is not skipped."""
    sides, geoms = [], []
    for pr in (pa, pb):
        umin, umax, vmin, vmax = BRepTools.UVBounds_s(pr.face)
        u, v = 0.5 * (umin + umax), 0.5 * (vmin + vmax)
        n = pr.normal_uv(u, v)
        q = pr.adaptor.Value(u, v)
        got = _radial(pr.adaptor, np.array([q.X(), q.Y(), q.Z()]))
        if n is None or got is None:
            return False
        r, geom = got
        if np.linalg.norm(r) <= tol:
            return False
        sides.append(float(n @ r) > 0)
        geoms.append(geom)
    (ka, ca, da, ra), (kb, cb, db, rb) = geoms
    if ka != kb or sides[0] != sides[1] or not np.allclose(ra, rb, rtol=0.0, atol=tol):
        return False
    if da is None:
        return bool(np.linalg.norm(ca - cb) <= tol)
    if abs(abs(float(da @ db)) - 1.0) > 1e-12:
        return False
    off = cb - ca
    if ka == "cylinder":  # one axis line
        return bool(np.linalg.norm(off - float(off @ da) * da) <= tol)
    return bool(np.linalg.norm(off) <= tol)


def touching_curved_faces(table: FaceTable, tol: float) -> list[dict[str, Any]]:
    """Report every touching face pair of different parts where at least one face is curved.

    tol: distance (mm) under which faces count as touching (the coincidence tolerance plus gap).
    Returns dicts {part_i, part_j, surface_i, surface_j, location [x, y, z], distance} with
    part_i < part_j.
    """
    curved = np.flatnonzero(~table.planar)
    if len(curved) == 0:
        return []
    deflection = 5e-3 * table.length
    step = 1e-4 * table.length  # how far past the gap a touching point must lead into the other part
    probes: dict[int, _Probe] = {}

    def probe(k: int) -> _Probe:
        if k not in probes:
            probes[k] = _Probe(table, k, deflection)
        return probes[k]

    lo, hi = table.bbox[:, :3] - tol, table.bbox[:, 3:] + tol
    out: list[dict[str, Any]] = []
    done: set[tuple[int, int]] = set()
    screen: dict = {}
    for a in curved.tolist():
        near = np.all(lo <= hi[a], axis=1) & np.all(lo[a] <= hi, axis=1) & (table.part != table.part[a])
        for b in np.flatnonzero(near).tolist():
            key = (min(a, b), max(a, b))
            if key in done:
                continue
            done.add(key)
            if _cannot_touch(probe(a), probe(b), tol):
                continue
            na, sa = _normal_samples(probe(a), screen, a)
            nb, sb = _normal_samples(probe(b), screen, b)
            if na is not None and nb is not None:
                if float(np.max(-(na @ nb.T))) < np.cos(min(np.pi, sa + sb + 1e-2)):
                    continue  # no normal of a can be opposite to one of b
            sol_a, sol_b = table.solids[table.part[a]], table.solids[table.part[b]]
            hit = _touch_point(probe(a), probe(b), table.bbox[b], tol, sol_b, step)
            if hit is None and not table.planar[b]:
                hit = _touch_point(probe(b), probe(a), table.bbox[a], tol, sol_a, step)
            if hit is None:
                continue
            fa, fb = (a, b) if table.part[a] < table.part[b] else (b, a)
            out.append(
                {
                    "part_i": int(table.part[fa]),
                    "part_j": int(table.part[fb]),
                    "surface_i": surface_type_name(table.faces[fa]),
                    "surface_j": surface_type_name(table.faces[fb]),
                    "location": hit[0].tolist(),
                    "distance": hit[1],
                }
            )
    return out
