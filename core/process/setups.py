"""Setups of a cnc3 part, chosen by construction, and the face each one makes.

A part's cut faces lie on its cone planes Pi_ik, on tooth caps parallel to them, and on tooth / pocket
walls (and their rounds) that contain n_ik.  So the setup along the part's outward normal on Pi_ik,
d_ik = (t_k - t_i) / |t_k - t_i|, makes every face of that interface: the plane and the caps are
floors (outward normal d), the walls are walls (normal perpendicular to d), the rounds are cylinders
about axes along d.  A part's setups are the distinct d_ik of the neighbours whose interface is cut
into it, ordered by the cut area each can make (largest first: the first setup is the stock's frame).

This module is the design's own bookkeeping; whether the parts really can be cut (reach, radii,
slot widths) is decided by the independent checker core.fabrication.cnc3.  Lengths in mm, areas mm^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import build123d as bd
import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_Cylinder, GeomAbs_Plane
from OCP.TopAbs import TopAbs_REVERSED

from core.model.cones import ConePartition

PARALLEL_TOL = 1e-6  # |cos| within this of 1 (or 0): parallel (perpendicular)


@dataclass
class FaceKind:
    """A cut face: planar (outward normal), cylinder (axis) or other; its area (mm^2)."""

    kind: str
    vector: np.ndarray | None
    area: float


@dataclass
class PartSetups:
    """The setups of one part (unit tool-axis directions, model frame) and the cut area each makes."""

    setups: list[np.ndarray]
    cut_area_per_setup: list[float]
    unassigned_area: float
    cut_area: float
    neighbours: list[int] = field(default_factory=list)  # 0-based neighbour of each setup


def outward_plane(face) -> tuple[np.ndarray, np.ndarray] | None:
    """(outward unit normal, a point of its plane) of a planar TopoDS_Face, else None."""
    ad = BRepAdaptor_Surface(face)
    if ad.GetType() != GeomAbs_Plane:
        return None
    ax = ad.Plane().Position()
    d, o = ax.Direction(), ax.Location()
    n = np.array([d.X(), d.Y(), d.Z()])
    return (-n if face.Orientation() == TopAbs_REVERSED else n), np.array([o.X(), o.Y(), o.Z()])


def face_kind(face: bd.Face) -> FaceKind:
    """Planar faces with their outward normal, cylinders with their axis, anything else as "other"."""
    plane = outward_plane(face.wrapped)
    if plane is not None:
        return FaceKind("plane", plane[0], face.area)
    ad = BRepAdaptor_Surface(face.wrapped)
    t = ad.GetType()
    if t == GeomAbs_Cylinder:
        d = ad.Cylinder().Axis().Direction()
        return FaceKind("cylinder", np.array([d.X(), d.Y(), d.Z()]), face.area)
    return FaceKind("other", None, face.area)


def makes(kind: FaceKind, d: np.ndarray) -> bool:
    """Can the setup along d make this face as a floor, a wall or a round (by orientation alone)?"""
    if kind.vector is None:
        return False
    c = float(kind.vector @ d)
    if kind.kind == "plane":
        return c > 1 - PARALLEL_TOL or abs(c) < PARALLEL_TOL
    return abs(c) > 1 - PARALLEL_TOL


def interface_directions(partition: ConePartition, i: int) -> list[tuple[int, np.ndarray]]:
    """(neighbour k, d_ik): part i's outward normal on each of its cone planes."""
    out = []
    for k in partition.neighbours(i):
        d = partition.directions[k] - partition.directions[i]
        out.append((int(k), d / np.linalg.norm(d)))
    return out


def part_setups(part: bd.Shape, is_cut: list[bool], partition: ConePartition, i: int) -> PartSetups:
    """The setups part i needs (see the module doc): one per distinct d_ik whose plane carries a cut face."""
    kinds = [face_kind(f) for f, c in zip(part.faces(), is_cut) if c]
    cands: list[tuple[int, np.ndarray]] = []
    for k, d in interface_directions(partition, i):
        has_floor = any(fk.kind == "plane" and float(fk.vector @ d) > 1 - PARALLEL_TOL for fk in kinds)
        if has_floor and not any(float(d @ e) > 1 - PARALLEL_TOL for _, e in cands):  # dedupe parallel ones
            cands.append((k, d))
    reach = [sum(fk.area for fk in kinds if makes(fk, d)) for _, d in cands]
    order = sorted(range(len(cands)), key=lambda s: (-reach[s], s))
    areas = [0.0] * len(order)
    left = 0.0
    for fk in kinds:  # each face to the first setup (in order) that makes it
        slot = next((r for r, s in enumerate(order) if makes(fk, cands[s][1])), None)
        if slot is None:
            left += fk.area
        else:
            areas[slot] += fk.area
    return PartSetups(
        [cands[s][1] for s in order], areas, left, float(sum(fk.area for fk in kinds)), [cands[s][0] for s in order]
    )


def cut_face_flags(part: bd.Shape, shape: bd.Shape, tol: float) -> list[bool]:
    """For each face of part: True when it is a cut face, i.e. a point inside it lies strictly inside the
    input shape (more than tol mm from its surface); the input's own faces classify ON."""
    from OCP.BOPTools import BOPTools_AlgoTools3D
    from OCP.BRepClass3d import BRepClass3d_SolidClassifier
    from OCP.IntTools import IntTools_Context
    from OCP.TopAbs import TopAbs_IN
    from OCP.gp import gp_Pnt, gp_Pnt2d

    context = IntTools_Context()
    classifier = BRepClass3d_SolidClassifier(shape.wrapped)
    out = []
    for f in part.faces():
        on, uv = gp_Pnt(), gp_Pnt2d()
        if BOPTools_AlgoTools3D.PointInFace_s(f.wrapped, on, uv, context) != 0:
            raise RuntimeError(f"no point inside a face of area {f.area:.4g} mm^2 was found")
        classifier.Perform(on, tol)
        out.append(classifier.State() == TopAbs_IN)
    return out


def setup_frame(d: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose rows are the setup frame's x, y, z axes in the model frame (z = d, the tool
    axis); x is the model axis least aligned with d, made perpendicular (deterministic)."""
    z = np.asarray(d, float) / np.linalg.norm(d)
    a = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = a - (a @ z) * z
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


def in_setup_frame(part: bd.Shape, d: np.ndarray) -> tuple[bd.Shape, dict]:
    """The part moved into its setup frame: tool axis d -> +Z, bounding box corner at the origin (the
    stock face down on z = 0).  Returns (moved copy, {"x", "y", "z": model-frame axes, "origin": the
    model point that maps to 0}) so CAM coordinates can be mapped back: p_model = origin + R^T q."""
    rot = setup_frame(d)
    bb = _transformed(part, rot, np.zeros(3)).bounding_box()
    low = np.array([bb.min.X, bb.min.Y, bb.min.Z])
    moved = _transformed(part, rot, -low)
    origin = rot.T @ low
    return moved, {"x": rot[0].tolist(), "y": rot[1].tolist(), "z": rot[2].tolist(), "origin": origin.tolist()}


def bed_area(part: bd.Shape, d: np.ndarray) -> float:
    """mm^2 of the part's planar faces that lie on the machine bed in setup d: outward normal -d, at the
    part's lowest extent along d (within 1e-6 of its diagonal).  0 means the part rests on an edge or a
    curved face in that setup (a mitred beam cut along its mitre's normal) and must be held in a fixture."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    down = []  # (offset along d, face) of the planar faces facing the bed
    for f in part.faces():
        plane = outward_plane(f.wrapped)
        if plane is not None and float(plane[0] @ d) < -1 + PARALLEL_TOL:
            down.append((float(plane[1] @ d), f))
    if not down:
        return 0.0
    bb = _transformed(part, setup_frame(d), np.zeros(3)).bounding_box(optimal=True)  # z = the offset along d
    tol = 1e-6 * float(bb.diagonal)
    return float(sum(f.area for h, f in down if abs(h - bb.min.Z) <= tol))


def _transformed(part: bd.Shape, rot: np.ndarray, shift: np.ndarray) -> bd.Shape:
    """q = rot p + shift, as an exact OCCT transformation (a copy)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Trsf

    t = gp_Trsf()
    t.SetValues(*rot[0], float(shift[0]), *rot[1], float(shift[1]), *rot[2], float(shift[2]))
    out = bd.Solid(BRepBuilderAPI_Transform(part.wrapped, t, True).Shape())
    out.label, out.color = part.label, part.color
    return out
