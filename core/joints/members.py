"""Joints from members: solids that meet (beams, boards) -> one shape to split, one part per member.

`joint_from_members(members)` fuses the members into one solid (the shape the pipeline splits) and gives
each member a default disassembly direction: its long axis (the longest side of its optimal oriented
bounding box; for a board, the in-plane side along which the others sit furthest off-centre), signed so
that moving along it leaves the common region, i.e. the part of the others that lies in or against the
member.  Part i of the design is member i: it keeps the member's label and colour.

All lengths are millimetres.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import build123d as bd
import numpy as np
from OCP.Bnd import Bnd_OBB
from OCP.BRepBndLib import BRepBndLib

from core.errors import InputError

MIN_MEMBERS = 2
MAX_MEMBERS = 6
# a side at least this many times the next one makes it "the" long side (a beam; else a board or a block)
LONG_RATIO = 1.5
# common region closer to the member's centre than this share of its length along every candidate axis:
# no side points away from the others, so every axis of the box is a candidate
CENTRED = 0.05


class MemberError(InputError):
    """Members that cannot form a joint (count, validity, not touching, tool too large)."""


@dataclass
class Member:
    """One member of a joint.

    solid:     the member (build123d Solid, mm).
    label:     its name; the design's part keeps it.
    color:     RGB 0..1, or None for the default palette colour.
    direction: its disassembly direction (any length), or None for the default (its long axis).
    held:      the member stays put (its direction is zero; a post that holds the others).
    """

    solid: bd.Solid
    label: str
    color: tuple[float, float, float] | None = None
    direction: np.ndarray | None = None
    held: bool = False


@dataclass
class Frame:
    """A member's optimal oriented bounding box: centre (3,), unit axes (3, 3) rows, half sizes (3,) mm."""

    center: np.ndarray
    axes: np.ndarray
    half: np.ndarray

    @property
    def section(self) -> float:
        """The member's smallest section dimension (mm): the box's shortest side."""
        return float(2 * self.half.min())


@dataclass
class Joint:
    """Members fused into the shape to split.

    shape:      the union of the members (one valid Solid).
    members:    the members, in part order.
    directions: (K, 3) unit directions in part order (zero rows for held members).
    labels, colors: per part (colors None where the member has none).
    why:        per member, one line saying where its direction came from.
    frames:     per member, its oriented bounding box.
    """

    shape: bd.Solid
    members: list[Member]
    directions: np.ndarray
    labels: list[str]
    colors: list[tuple[float, float, float] | None]
    why: list[str]
    frames: list[Frame] = field(default_factory=list)

    def to_dict(self) -> dict:
        """The record of design.json's "members" entry."""
        return {"labels": self.labels, "directions": self.directions.tolist(), "why": self.why,
                "held": [m.held for m in self.members],
                "sections_mm": [f.section for f in self.frames]}


def member_frame(solid: bd.Solid) -> Frame:
    """The solid's optimal oriented bounding box (OCCT Bnd_OBB, optimal mode: exact for boxes)."""
    obb = Bnd_OBB()
    BRepBndLib.AddOBB_s(solid.wrapped, obb, True, True, False)
    c = obb.Center()
    axes = np.array([[v.X(), v.Y(), v.Z()] for v in (obb.XDirection(), obb.YDirection(), obb.ZDirection())])
    half = np.array([obb.XHSize(), obb.YHSize(), obb.ZHSize()])
    return Frame(np.array([c.X(), c.Y(), c.Z()]), axes, half)


def _frame_box(frame: Frame, pad: float) -> bd.Solid:
    """The frame's box grown by `pad` mm on every side, as a solid."""
    size = 2 * (frame.half + pad)
    x, z = frame.axes[0], frame.axes[2]
    corner = frame.center - frame.axes.T @ (frame.half + pad)
    plane = bd.Plane(origin=tuple(corner), x_dir=tuple(x), z_dir=tuple(z))
    return bd.Solid.make_box(*size, plane)


def _check_member(m: Member, k: int) -> None:
    if not isinstance(m.solid, bd.Solid) or m.solid.wrapped is None or m.solid.wrapped.IsNull():
        raise MemberError(f"member {k + 1} ({m.label}) is not a solid; give each member as one closed solid")
    if not m.solid.is_valid or not m.solid.volume > 0:
        raise MemberError(f"member {k + 1} ({m.label}) is not a valid closed solid (volume {m.solid.volume:.6g} "
                          "mm^3); repair it (Part > Check geometry) or re-export it")


def _check_touching(members: list[Member], tol: float) -> None:
    """Every member must touch or overlap the union of the others (within tol mm)."""
    for k, m in enumerate(members):
        others = bd.Compound([o.solid for j, o in enumerate(members) if j != k])
        gap = m.solid.distance_to(others)
        if gap > tol:
            raise MemberError(f"member {k + 1} ({m.label}) does not touch the others (gap {gap:.4g} mm); move it "
                              "so that it meets them")


def fuse_members(members: list[Member]) -> bd.Solid:
    """The members' union as one valid solid (coplanar faces merged); MemberError naming the defect."""
    union = members[0].solid.fuse(*[m.solid for m in members[1:]]).clean()
    solids = union.solids()
    if len(solids) != 1:
        raise MemberError(f"the members' union is {len(solids)} separate solids, not one: members that only "
                          "touch along an edge or at a point do not join; let them share a face or overlap")
    shape = solids[0]
    if not shape.is_valid:
        raise MemberError("the members' union is not a valid solid; check the members for gaps or slivers")
    return shape


def common_center(k: int, members: list[Member], frame: Frame, pad: float) -> np.ndarray | None:
    """Centroid (mm) of the others' material in or against member k (inside its box grown by pad), or None."""
    box = _frame_box(frame, pad)
    others = [o.solid for j, o in enumerate(members) if j != k]
    near = box.intersect(*others) if len(others) > 1 else box.intersect(others[0])
    solids = near.solids() if near is not None else []
    vol = sum(s.volume for s in solids)
    if vol <= 0:
        return None
    return sum((np.array(tuple(s.center(bd.CenterOf.MASS))) * s.volume for s in solids), np.zeros(3)) / vol


def default_direction(frame: Frame, common: np.ndarray) -> tuple[np.ndarray, str]:
    """The long axis pointing away from the common region, and why (one line).

    Candidates: the long side of a beam; both large sides of a board; every side of a block, or of any
    member whose common region sits at its centre along the candidates.  Among them the one along which
    the common region is furthest off-centre (relative to that side's length) wins; its sign points away.
    """
    order = np.argsort(-frame.half)
    h = frame.half[order]
    if h[0] >= LONG_RATIO * h[1]:
        cands, kind = [order[0]], "long axis"
    elif h[1] >= LONG_RATIO * h[2]:
        cands, kind = [order[0], order[1]], "in-plane axis"
    else:
        cands, kind = list(order), "box axis"
    offset = frame.axes @ (frame.center - common)  # member centre relative to the common region, per axis
    rel = np.abs(offset) / frame.half

    def best(axes):
        return max(axes, key=lambda a: rel[a])

    a = best(cands)
    if rel[a] < CENTRED and len(cands) < 3:
        a, kind = best(list(order)), "box axis (the others meet it at its middle)"
    d = frame.axes[a] * (1.0 if offset[a] >= 0 else -1.0) + 0.0  # + 0.0: no -0 in reports
    return d, f"{kind} {np.round(d, 4).tolist()}, away from where the others meet it"


def as_member(item, k: int) -> Member:
    """A Member from a Member or a build123d Solid (label from the solid, else "member N")."""
    if isinstance(item, Member):
        return item
    if isinstance(item, bd.Solid):
        label = item.label if isinstance(item.label, str) and item.label.strip() else f"member {k + 1}"
        color = tuple(item.color)[:3] if getattr(item, "color", None) is not None else None
        return Member(item, label, color)
    raise MemberError(f"member {k + 1} is a {type(item).__name__}; give build123d Solids, core.joints.Member "
                      "objects or STEP file paths")


def joint_from_members(members, directions=None) -> Joint:
    """Fuse 2-6 members into a Joint with one direction per member.

    members:    Members or build123d Solids, in part order.
    directions: optional (K, 3) overrides in member order; a row may be None (keep the default).  A member's
                own `direction` overrides its default too; a held member's direction is zero.
    Raises MemberError (an InputError) naming the member at fault.
    """
    members = [as_member(m, k) for k, m in enumerate(members)]
    if not MIN_MEMBERS <= len(members) <= MAX_MEMBERS:
        raise MemberError(f"{len(members)} member(s) given; a joint takes {MIN_MEMBERS} to {MAX_MEMBERS} members")
    if directions is not None and len(directions) != len(members):
        raise MemberError(f"{len(directions)} directions for {len(members)} members; give one per member")
    for k, m in enumerate(members):
        _check_member(m, k)
    frames = [member_frame(m.solid) for m in members]
    scale = max(float(np.linalg.norm(f.half)) for f in frames)
    tol = max(1e-3, 1e-6 * scale)  # mm: touching within modelling tolerance
    _check_touching(members, tol)
    shape = fuse_members(members)
    pad = max(0.05, 1e-3 * min(f.section for f in frames))  # mm: catches the others' faces that touch member k
    dirs, why = [], []
    for k, (m, f) in enumerate(zip(members, frames)):
        given = directions[k] if directions is not None else None
        if m.held:
            dirs.append(np.zeros(3))
            why.append("held: stays put")
        elif given is not None or m.direction is not None:
            d = np.asarray(given if given is not None else m.direction, dtype=float)
            if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
                raise MemberError(f"direction of member {k + 1} ({m.label}) must be a finite non-zero [x, y, z]")
            dirs.append(d / np.linalg.norm(d))
            why.append("given")
        else:
            c = common_center(k, members, f, pad)
            if c is None:  # touching only within tolerance: _check_touching passed, the box missed it
                raise MemberError(f"member {k + 1} ({m.label}) only grazes the others; let it share a face")
            d, reason = default_direction(f, c)
            dirs.append(d)
            why.append(reason)
    return Joint(shape, members, np.array(dirs), [m.label for m in members], [m.color for m in members], why,
                 frames)


def check_tool_fits(joint: Joint, tool_radius: float) -> None:
    """A flat end mill of radius R must fit every member's section: 2R < smallest section side (mm)."""
    if not np.isfinite(tool_radius) or tool_radius <= 0:
        raise MemberError(f"--tool-radius must be a positive number of millimetres, got {tool_radius}")
    for k, (m, f) in enumerate(zip(joint.members, joint.frames)):
        if not 2 * tool_radius < f.section:
            raise MemberError(f"tool radius {tool_radius:g} mm is too large for member {k + 1} ({m.label}): its "
                              f"smallest section is {f.section:.4g} mm, the tool needs 2R < {f.section:.4g} mm; "
                              "use a smaller tool")
