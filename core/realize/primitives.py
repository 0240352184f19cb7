"""Primitive regions G_i that tile space (docs/design.md section 4.4, "Realization"), with the clearance built in.

G_i = (F_i  union  teeth owned by i)  minus  teeth owned by i's neighbours, bounded by a box B
around the shape.  With clearance c every mating plane is moved back by c/2 before any boolean
(docs/design.md section 8, "Clearance": this gives exact parallel gaps):

* cone:  F_i^c = B  intersect  {x : n_ik . (x - C) >= c/2 for every neighbour k} (signs so F_i is +);
* own tooth (kept by its owner): side walls and cap moved in by c/2, base reaching back to the
  owner's shifted cone plane (s = -c/2), so the tooth crosses the gap and joins its part;
* neighbour's tooth (cut from the non-owner): walls and cap moved out by c/2, base extended a
  little into the owner's side so the cut has no coplanar faces.

Coordinates of a tooth: s measured from Pi_ij along the sweep w (into the non-owner's cone).
Lengths in model units (mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import build123d as bd
import numpy as np

from core.geometry.topology import raw_faces
from core.model.cones import ConePartition
from core.model.interface import InterfaceModel, PairInterface, Tooth
from core.realize.booleans import cut, fuse, single
from core.realize.polyhedra import convex_from_halfspaces, halfspace_vertices


@dataclass(frozen=True)
class ToothRef:
    """Where a tooth sits: pair (i, j), index in the pair's list, owner and the part it reaches into."""

    i: int
    j: int
    index: int
    owner: int
    other: int


@dataclass
class ToothFrame:
    """Rectangle centre p0 on Pi_ij, in-plane axes u, v, sweep w (unit, into the non-owner)."""

    p0: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray


def tooth_frame(pair: PairInterface, tooth: Tooth) -> ToothFrame:
    n = pair.normal
    w = -n if tooth.owner == pair.i else n
    u = tooth.axis_u - (tooth.axis_u @ n) * n  # keep u in the plane even if the record is slightly off
    u /= np.linalg.norm(u)
    return ToothFrame(tooth.center, u, np.cross(n, u), w)


def box_points(f: ToothFrame, hu: float, hv: float, s0: float, s1: float) -> np.ndarray:
    """The 8 corners of {|u| <= hu, |v| <= hv, s0 <= s <= s1} in the tooth frame (mm)."""
    pts = []
    for s in (s0, s1):
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pts.append(f.p0 + su * hu * f.u + sv * hv * f.v + s * f.w)
    return np.array(pts)


def iter_teeth(model: InterfaceModel):
    for pair in model.pairs:
        for k, tooth in enumerate(pair.teeth):
            other = pair.j if tooth.owner == pair.i else pair.i
            yield ToothRef(pair.i, pair.j, k, tooth.owner, other), pair, tooth


def cone_halfspaces(partition: ConePartition, i: int, shift: float) -> tuple[np.ndarray, np.ndarray]:
    """F_i shifted in by `shift` as rows a.x <= b:  -(n_ik).(x - C) <= -shift for each neighbour k."""
    rows, rhs = [], []
    for k in partition.neighbours(i):
        d = partition.directions[i] - partition.directions[k]
        n = d / np.linalg.norm(d)  # points into F_i
        rows.append(-n)
        rhs.append(-(n @ partition.center) - shift)
    return np.array(rows), np.array(rhs)


def box_halfspaces(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.vstack([np.eye(3), -np.eye(3)]), np.concatenate([hi, -lo])


def cone_solid(
    partition: ConePartition, i: int, lo: np.ndarray, hi: np.ndarray, shift: float, cap_three: bool = True
) -> bd.Solid:
    """F_i shifted in by `shift` (mm) and cut to the box; shifted cones get an apex cap (_apex_cap).

    cap_three=False caps only cones of 4+ planes: 3 shifted planes still meet in one vertex (no
    micro-edges), and the cap's face, normal to the cone's axis, is one no cnc3 setup can cut."""
    a1, b1 = cone_halfspaces(partition, i, shift)
    a2, b2 = box_halfspaces(lo, hi)
    a, b = np.vstack([a1, a2]), np.concatenate([b1, b2])
    if shift > 0 and (cap_three or len(a1) >= 4):
        a, b = _apex_cap(a, b, partition.center, shift, len(a1))
    return convex_from_halfspaces(a, b)


def _apex_cap(
    a: np.ndarray, b: np.ndarray, center: np.ndarray, shift: float, n_cone: int
) -> tuple[np.ndarray, np.ndarray]:
    """The half-spaces plus one that cuts off the apex of a shifted cone.

    Four or more cone planes meet at C; shifted by the clearance they no longer meet in one point
    and leave micro-edges there (3e-6 mm on the torus with 6 spread directions), which OCCT turns
    into invalid regions.  A cap plane normal to the cone's axis, `shift` beyond the last apex
    vertex, removes them: the parts then leave a void a few clearances wide around C, inside the
    gaps that the clearance opens anyway (contacts are judged on the nominal parts)."""
    pts, _, _ = halfspace_vertices(a, b)
    box_a, box_b = a[n_cone:], b[n_cone:]
    on_box = np.any(np.abs(pts @ box_a.T - box_b) <= 1e-9 * float(np.abs(box_b).max()), axis=1)
    apex = pts[~on_box]
    if len(apex) == 0:
        return a, b
    axis = pts.mean(axis=0) - center  # the centroid of a convex cone piece lies inside it
    axis /= np.linalg.norm(axis)
    depth = float(((apex - center) @ axis).max()) + shift
    return np.vstack([a, -axis]), np.append(b, -float(axis @ center) - depth)


def frame_box(f: ToothFrame, hu: float, hv: float, s0: float, s1: float, corner: float = 0.0) -> bd.Solid:
    """{|u| <= hu, |v| <= hv, s0 <= s <= s1} as an OCCT box in the tooth frame (exact, no hull).

    corner (mm) > 0 rounds the 4 edges along the sweep w with that radius (a rounded-rectangle prism,
    still convex and inside the box; the cnc3 process: core.process.options.Process.tooth_corner)."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    if corner > 0:
        return _rounded_prism(f, hu, hv, s0, s1, corner)
    y = np.cross(f.w, f.u)  # the box's own y axis (= +-v)
    origin = f.p0 - hu * f.u - hv * y + s0 * f.w
    ax = gp_Ax2(gp_Pnt(*map(float, origin)), gp_Dir(*map(float, f.w)), gp_Dir(*map(float, f.u)))
    return bd.Solid(BRepPrimAPI_MakeBox(ax, 2 * hu, 2 * hv, s1 - s0).Solid())


def _rounded_prism(f: ToothFrame, hu: float, hv: float, s0: float, s1: float, r: float) -> bd.Solid:
    """The rounded rectangle (half extents hu, hv, corner radius r) at s0 swept to s1 along w; one
    prism of an exact wire (lines and circle arcs), ~10x faster than filleting a box."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
    from OCP.GC import GC_MakeArcOfCircle
    from OCP.gp import gp_Pnt, gp_Vec

    if r >= min(hu, hv) * (1 - 1e-9):
        raise ValueError(f"corner radius {r} mm does not fit a tooth of half extents {hu}, {hv} mm")
    y = np.cross(f.w, f.u)
    o = f.p0 + s0 * f.w

    def pnt(a: float, b: float) -> gp_Pnt:
        return gp_Pnt(*map(float, o + a * f.u + b * y))

    centres = [(hu - r, hv - r), (r - hu, hv - r), (r - hu, r - hv), (hu - r, r - hv)]
    arcs = [
        [(cx + r * np.cos(0.5 * np.pi * (k + t)), cy + r * np.sin(0.5 * np.pi * (k + t))) for t in (0.0, 0.5, 1.0)]
        for k, (cx, cy) in enumerate(centres)
    ]
    wire = BRepBuilderAPI_MakeWire()
    for k, (p0, pm, p1) in enumerate(arcs):
        wire.Add(BRepBuilderAPI_MakeEdge(GC_MakeArcOfCircle(pnt(*p0), pnt(*pm), pnt(*p1)).Value()).Edge())
        wire.Add(BRepBuilderAPI_MakeEdge(pnt(*p1), pnt(*arcs[(k + 1) % 4][0])).Edge())
    face = BRepBuilderAPI_MakeFace(wire.Wire(), True).Face()
    return bd.Solid(BRepPrimAPI_MakePrism(face, gp_Vec(*map(float, (s1 - s0) * f.w))).Shape())


@dataclass
class Primitives:
    """Per part: its shifted cone (with its separating steps), the tooth solids it keeps and the holes it gets."""

    cones: list[bd.Solid]
    own: list[list[bd.Solid]]
    holes: list[list[bd.Solid]]
    box: tuple[np.ndarray, np.ndarray]
    convex: list[bd.Solid]  # the cones before separating steps (the same solids when there are none)


def build_primitives(
    model: InterfaceModel,
    partition: ConePartition,
    lo: np.ndarray,
    hi: np.ndarray,
    clearance: float = 0.0,
    corner: float = 0.0,
) -> Primitives:
    """Exact convex solids for every cone and tooth; lo/hi bound the box B (mm).

    corner (mm): nominal corner radius r0 of every tooth footprint; the tooth keeps r0 - c/2 and its
    hole gets r0 + c/2 about the same axes, so the gap stays c around the rounds too."""
    k = model.n_parts
    h = clearance / 2
    convex = [cone_solid(partition, i, lo, hi, h, cap_three=corner <= 0) for i in range(k)]  # corner > 0: cnc3
    cones = convex
    if model.steps:  # separating steps against thin wedges (core.realize.thin_steps)
        from core.realize.thin_steps import stepped_cones_brep

        cones = stepped_cones_brep(convex, partition, model.steps, lo, hi, clearance)
    own: list[list[bd.Solid]] = [[] for _ in range(k)]
    holes: list[list[bd.Solid]] = [[] for _ in range(k)]
    for ref, pair, tooth in iter_teeth(model):
        # the hole's base goes past the non-owner's shifted plane (s = +c/2) into the owner's side
        ext = h + 0.25 * min(tooth.half_u, tooth.half_v, tooth.depth)
        f = tooth_frame(pair, tooth)
        # a separating step may give the hole's base (in the owner's cone) to the other part: the tooth
        # then keeps its base there too, so the regions still tile
        base = h - ext if model.steps else -h
        own[ref.owner].append(
            frame_box(f, tooth.half_u - h, tooth.half_v - h, base, tooth.depth - h, corner - h if corner > 0 else 0.0)
        )
        holes[ref.other].append(
            frame_box(f, tooth.half_u + h, tooth.half_v + h, -ext, tooth.depth + h, corner + h if corner > 0 else 0.0)
        )
    return Primitives(cones, own, holes, (lo, hi), convex)


def primitive_planes(prims: Primitives) -> list[tuple[np.ndarray, float]]:
    """Every plane (unit n, d with n.x = d) of the cones and teeth, the box's excluded."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Plane

    lo, hi = prims.box
    out: list[tuple[np.ndarray, float]] = []
    for solid in prims.cones + [s for ss in prims.own + prims.holes for s in ss]:
        for f in raw_faces(solid):  # faces() order, without a build123d wrapper per face
            ad = BRepAdaptor_Surface(f)
            if ad.GetType() != GeomAbs_Plane:
                continue  # the rounds of rounded teeth (cnc3)
            pl = ad.Plane()
            d, o = pl.Axis().Direction(), pl.Location()
            n = np.array([d.X(), d.Y(), d.Z()])
            e = float(n @ np.array([o.X(), o.Y(), o.Z()]))
            axis = int(np.argmax(np.abs(n)))
            bound = hi[axis] if n[axis] > 0 else -lo[axis]
            if abs(abs(n[axis]) - 1) < 1e-12 and abs(e - bound) <= 1e-9 * max(1.0, abs(bound)):
                continue  # a face of the bounding box
            out.append((n, e))
    if not out:
        return out
    # drop repeats (shared planes of neighbouring primitives)
    arr = np.array([np.append(n, e) for n, e in out])
    key = np.round(arr / np.array([1e-9, 1e-9, 1e-9, 1e-9 * max(1.0, float(np.abs(arr[:, 3]).max()))]))
    _, first = np.unique(key, axis=0, return_index=True)
    return [out[k] for k in sorted(first)]


def region(prims: Primitives, i: int) -> bd.Shape:
    """G_i = (F_i^c minus holes) union own teeth, one boolean each."""
    g: bd.Shape = prims.cones[i]
    if prims.holes[i]:
        g = single(cut(g, prims.holes[i])[0])
    if prims.own[i]:
        g = single(fuse(g, prims.own[i])[0])
    return g
