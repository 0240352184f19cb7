"""Joints from members: solids that meet (beams, boards) -> one shape to split, one part per member.

`joint_from_members(members)` fuses the members into one solid (the shape the pipeline splits) and gives
each member a default disassembly direction: its long axis (the longest side of its optimal oriented
bounding box; for a board, the in-plane side along which the others sit furthest off-centre), signed so
that moving along it leaves the common region, i.e. the part of the others that lies in or against the
member.  Boards that form a carcass corner default to their outer face normals instead, the directions
their board joint moves them along (core.joints.board_joint.board_defaults).  Part i of the design is member i: it keeps the member's label and colour.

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
OWN_SHARE = 1e-6  # of a member's volume: less outside the others is none (a member given twice)
# a side at least this many times the next one makes it "the" long side (a beam; else a board or a block)
LONG_RATIO = 1.5
# common region closer to the member's centre than this share of its length along every candidate axis:
# no side points away from the others, so every axis of the box is a candidate
CENTRED = 0.05
# two default directions closer than this cosine are the same motion (the pipeline refuses repeats)
PARALLEL = 0.99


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
    node:       where the members meet (mm, inside the union; see joint_node), or None.
    given:      per member, True where the caller set its direction (a row, Member.direction or held).
    """

    shape: bd.Solid
    members: list[Member]
    directions: np.ndarray
    labels: list[str]
    colors: list[tuple[float, float, float] | None]
    why: list[str]
    frames: list[Frame] = field(default_factory=list)
    node: np.ndarray | None = None
    given: list[bool] = field(default_factory=list)

    def directions_source(self) -> dict:
        """design.json's inputs.directions_source: "members" where the directions are the member defaults
        ("given": the 1-based members the caller set, if some), "explicit" where the caller set every one."""
        given = [k + 1 for k, g in enumerate(self.given) if g]
        if given and len(given) == len(self.labels):
            return {"kind": "explicit"}
        return {"kind": "members"} | ({"given": given} if given else {})

    def to_dict(self) -> dict:
        """The record of design.json's "members" entry."""
        return {
            "labels": self.labels,
            "directions": self.directions.tolist(),
            "why": self.why,
            "held": [bool(np.linalg.norm(d) == 0) for d in self.directions],
            "sections_mm": [f.section for f in self.frames],
            "node": None if self.node is None else self.node.tolist(),
        }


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
    if not m.solid.is_valid or not _closed(m.solid) or not m.solid.volume > 0:
        raise MemberError(
            f"member {k + 1} ({m.label}) is not a valid closed solid (volume {m.solid.volume:.6g} "
            "mm^3); repair it (Part > Check geometry) or re-export it"
        )


def _closed(solid: bd.Solid) -> bool:
    """No free edge: every edge between two faces, but for a sphere's or cone's degenerate pole edges (which
    build123d's is_manifold counts as holes)."""
    from OCP.ShapeAnalysis import ShapeAnalysis_Shell

    shells = ShapeAnalysis_Shell()
    shells.LoadShells(solid.wrapped)
    shells.CheckOrientedShells(solid.wrapped, True)
    return not shells.HasFreeEdges()


def _check_touching(members: list[Member], tol: float) -> None:
    """Every member must touch or overlap the union of the others (within tol mm)."""
    for k, m in enumerate(members):
        others = bd.Compound([o.solid for j, o in enumerate(members) if j != k])
        gap = m.solid.distance_to(others)
        if gap > tol:
            raise MemberError(
                f"member {k + 1} ({m.label}) does not touch the others (gap {gap:.4g} mm); move it "
                "so that it meets them"
            )


def _check_own_material(members: list[Member], tol: float) -> None:
    """Every member must have material outside the others: one given twice, or lying wholly inside another,
    would get a part carved from the others' material, not its own."""
    for k, m in enumerate(members):
        others = [o.solid for j, o in enumerate(members) if j != k]
        if _vertex_outside(m.solid, others, tol):
            continue  # the cheap common case: a corner of it lies clear of every other member
        own = m.solid.cut(*others)
        if own is None or not own.volume > OWN_SHARE * m.solid.volume:
            raise MemberError(
                f"member {k + 1} ({m.label}) lies wholly inside the others (given twice?); each member needs "
                "material of its own: remove it or extend it"
            )


def _vertex_outside(solid: bd.Solid, others: list[bd.Solid], tol: float) -> bool:
    """Some vertex of solid lies outside every other solid by more than tol (so solid has material of its own
    beside it)."""
    from OCP.BRepClass3d import BRepClass3d_SolidClassifier
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_OUT

    for v in solid.vertices():
        p = gp_Pnt(v.X, v.Y, v.Z)
        if all(BRepClass3d_SolidClassifier(o.wrapped, p, tol).State() == TopAbs_OUT for o in others):
            return True
    return False


def fuse_members(members: list[Member]) -> bd.Solid:
    """The members' union as one valid solid (coplanar faces merged); MemberError naming the defect."""
    join = "members that only touch along an edge or at a point do not join; let them share a face or overlap"
    union = members[0].solid.fuse(*[m.solid for m in members[1:]])
    solids = union.solids()
    if len(solids) != 1:
        raise MemberError(f"the members' union is {len(solids)} separate solids, not one: {join}")
    shape = solids[0].clean()
    if not shape.is_valid:
        raise MemberError("the members' union is not a valid solid; check the members for gaps or slivers")
    return shape


def near_material(k: int, members: list[Member], frame: Frame, pad: float) -> list[tuple[float, np.ndarray]]:
    """The others' material in or against member k, as (volume mm^3, centroid mm) pieces: inside its box
    grown by pad mm (the overlap where they cross it, a pad-thick slab where they touch its faces)."""
    box = _frame_box(frame, pad)
    pieces = []
    for j, other in enumerate(members):
        if j == k:
            continue
        near = box.intersect(other.solid)
        for s in near.solids() if near is not None else []:
            pieces.append((float(s.volume), np.array(tuple(s.center(bd.CenterOf.MASS)))))
    return pieces


def _centroid(pieces: list[tuple[float, np.ndarray]]) -> np.ndarray:
    return sum((c * w for w, c in pieces), np.zeros(3)) / sum(w for w, _ in pieces)


def joint_node(shape: bd.Solid, pieces: list[tuple[float, np.ndarray]]) -> np.ndarray | None:
    """Where the members meet (mm): the centroid of all common pieces if it lies in the union, else the
    inside piece centroid nearest to it (an L of boards has its centroid in the air), else None."""
    mean = _centroid(pieces)
    inside = [
        c for _, c in sorted(pieces, key=lambda p: float(np.linalg.norm(p[1] - mean))) if shape.is_inside(tuple(c))
    ]
    if shape.is_inside(tuple(mean)):
        return mean
    return inside[0] if inside else None


def direction_candidates(frame: Frame, common: np.ndarray) -> list[tuple[float, np.ndarray, str]]:
    """The member's candidate directions, best first: (score, unit direction, why).

    Candidates: the long side of a beam; both large sides of a board; every side of a block, or of any
    member whose common region sits at its centre along the candidates.  The score is how far off-centre
    the common region sits along the side (share of the half length); the sign points away from it.
    The other sides follow as fall-backs (used when a better-placed member already took the direction).
    """
    order = [int(a) for a in np.argsort(-frame.half)]
    h = frame.half[order]
    if h[0] >= LONG_RATIO * h[1]:
        cands, kind = order[:1], "long axis"
    elif h[1] >= LONG_RATIO * h[2]:
        cands, kind = order[:2], "in-plane axis"
    else:
        cands, kind = order, "box axis"
    offset = frame.axes @ (frame.center - common)  # member centre relative to the common region, per axis
    rel = np.abs(offset) / frame.half
    if max(rel[a] for a in cands) < CENTRED and len(cands) < 3:
        cands, kind = order, "box axis (the others meet it at its middle)"
    out = []
    for a in sorted(order, key=lambda a: (a not in cands, -rel[a])):
        d = frame.axes[a] * (1.0 if offset[a] >= 0 else -1.0) + 0.0  # + 0.0: no -0 in reports
        why = kind if a in cands else "next box axis (a member nearer its end took the first choice)"
        out.append(
            (
                float(rel[a]) + (1.0 if a in cands else 0.0),
                d,
                f"{why} {np.round(d, 4).tolist()}, away from where the others meet it",
            )
        )
    return out


def assign_directions(
    candidates: list[list[tuple[float, np.ndarray, str]]], taken: list[np.ndarray], names: list[str]
) -> list[tuple[np.ndarray, str]]:
    """One candidate per member, no two parallel (nor parallel to a `taken` direction): the member with the
    clearest first choice picks first.  names: for the message, one per candidate list."""
    picks: dict[int, tuple[np.ndarray, str]] = {}
    used = [t for t in taken]
    for k in sorted(range(len(candidates)), key=lambda k: -candidates[k][0][0]):
        for _, d, why in candidates[k]:
            if all(float(d @ u) < PARALLEL for u in used):
                picks[k] = (d, why)
                used.append(d)
                break
        else:
            raise MemberError(
                f"{names[k]}: every side of it points where another member already moves; give the directions"
            )
    return [picks[k] for k in range(len(candidates))]


def as_member(item, k: int) -> Member:
    """A Member from a Member, a build123d Solid or a build123d shape holding one solid (a `Box(...)` or
    the result of `a - b` is a Part, not a Solid); label from the shape, else "member N"."""
    if isinstance(item, Member):
        return item
    solid = _one_solid(item, k)
    if solid is None:
        raise MemberError(
            f"member {k + 1} is a {type(item).__name__}; give build123d Solids, core.joints.Member "
            "objects or STEP file paths"
        )
    label, color = _label_and_colour(item)
    return Member(solid, label or f"member {k + 1}", color)


def _label_and_colour(item: bd.Shape) -> tuple[str | None, tuple[float, float, float] | None]:
    """item's own label and colour, else those of its leaf (bd.import_step gives a Compound, maybe named
    "COMPOUND" and without colour, whose solid's leaf carries the file's name and colour)."""
    from core.io.parts import real_label

    shapes = [item, *(item.leaves if isinstance(item, bd.Compound) else ())]
    labels = [real_label(s.label) for s in shapes if isinstance(s.label, str)]
    colors = [tuple(s.color)[:3] for s in shapes if getattr(s, "color", None) is not None]
    return next((x for x in labels if x), None), (colors[0] if colors else None)


def _one_solid(item, k: int) -> bd.Solid | None:
    """item's one solid (None: item holds no solid); MemberError when it holds several."""
    if isinstance(item, bd.Solid):
        return item
    if not isinstance(item, bd.Shape) or item.is_null:
        return None
    solids = item.solids()
    if len(solids) > 1:
        raise MemberError(
            f"member {k + 1} ({type(item).__name__}) holds {len(solids)} solids; give one solid per member"
        )
    return solids[0] if solids else None


def joint_from_members(members, directions=None, board_joint: bool = True) -> Joint:
    """Fuse 2-6 members into a Joint with one direction per member.

    members:    Members or build123d Solids, in part order.
    directions: optional (K, 3) overrides in member order; a row may be None (keep the default).  A member's
                own `direction` overrides its default too; a held member's direction is zero.
    board_joint: False: the member axes also for boards of a carcass corner (the cone route's defaults,
                when the board joint is not built).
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
    _check_own_material(members, tol)  # first: a member wholly inside another touches no boundary of it
    _check_touching(members, tol)
    shape = fuse_members(members)
    pad = max(0.05, 1e-3 * min(f.section for f in frames))  # mm: catches the others' faces that touch member k
    dirs: list[np.ndarray | None] = []
    why: list[str] = []
    for k, m in enumerate(members):
        given = directions[k] if directions is not None else None
        d = (
            np.asarray(given if given is not None else m.direction, dtype=float)
            if given is not None or m.direction is not None
            else None
        )
        if d is not None and (d.shape != (3,) or not np.all(np.isfinite(d))):
            raise MemberError(f"direction of member {k + 1} ({m.label}) must be three finite numbers [x, y, z]")
        if m.held or (d is not None and not np.max(np.abs(d)) > 0):
            # a zero direction holds the member, as it holds a part in core.design
            dirs.append(np.zeros(3))
            why.append("held: stays put")
        elif d is not None:
            d = d / np.max(np.abs(d))  # first: the norm of [1e300, 0, 0] overflows (and of 1e-300 underflows)
            dirs.append(d / np.linalg.norm(d))
            why.append("given")
        else:
            dirs.append(None)
            why.append("")
    near = [near_material(k, members, f, pad) for k, f in enumerate(frames)]
    for k, pieces in enumerate(near):
        if sum(w for w, _ in pieces) <= 0:  # touching within tolerance (_check_touching), yet the pad missed it
            raise MemberError(f"member {k + 1} ({members[k].label}) only grazes the others; let it share a face")
    free = [k for k, d in enumerate(dirs) if d is None]
    cands = [direction_candidates(frames[k], _centroid(near[k])) for k in free]
    fixed = [d for d in dirs if d is not None and np.linalg.norm(d) > 0]
    names = [f"member {k + 1} ({members[k].label})" for k in free]
    for k, (d, reason) in zip(free, assign_directions(cands, fixed, names)):
        dirs[k], why[k] = d, reason
    node = joint_node(shape, [p for pieces in near for p in pieces])
    given = [k not in free for k in range(len(members))]
    labels, colors = [m.label for m in members], [m.color for m in members]
    joint = Joint(shape, members, np.array(dirs), labels, colors, why, frames, node, given)
    from core.joints.board_joint import board_defaults  # late: board_joint builds on this module

    return board_defaults(joint) if board_joint else joint  # a carcass corner: its outer face normals


def check_tool_fits(joint: Joint, tool_radius: float) -> None:
    """A flat end mill of radius R must fit every member's section: 2R < smallest section side (mm)."""
    if not np.isfinite(tool_radius) or tool_radius <= 0:
        raise MemberError(f"--tool-radius must be a positive number of millimetres, got {tool_radius}")
    for k, (m, f) in enumerate(zip(joint.members, joint.frames)):
        if not 2 * tool_radius < f.section:
            raise MemberError(
                f"--tool-radius {tool_radius:g} mm is too large for member {k + 1} ({m.label}): its "
                f"smallest section is {f.section:.4g} mm, the tool needs 2R < {f.section:.4g} mm; "
                "use a smaller tool"
            )


def kept_defaults(members, rows, atol: float = 1e-5) -> tuple[list, Joint | None]:
    """rows (one direction per member, as the workbench's table holds them: its defaults shown to 6 digits)
    with None where a row is that member's default, so that the design takes the default and its record says
    the direction came from the member (design.md 9).  The rows unchanged where the design could take
    another direction than the row shows: where the defaults, with the other rows fixed, would move a kept
    one (an edited row took that member's first choice), and for boards whose defaults are their outer face
    normals (where the board joint cannot be built, the cone route takes the member axes instead).
    Also the Joint joint_from_members(members, kept) built on the way (design_members takes it, so the
    members are not fused again), or None where the rows go unchanged."""
    from core.joints.board_joint import BOARD_WHY  # late: board_joint builds on this module

    members = [as_member(m, k) for k, m in enumerate(members)]
    if len(rows) != len(members):
        raise MemberError(f"{len(rows)} directions for {len(members)} members; give one per member")
    try:
        joint = joint_from_members(members)
        kept = [None if _same_direction(row, d, atol) else row for row, d in zip(rows, joint.directions)]
        again = joint_from_members(members, kept) if any(r is not None for r in kept) else joint
    except MemberError:  # no defaults to keep (a member with no free side): every row is the user's
        return list(rows), None
    moved = not all(
        np.allclose(again.directions[k], joint.directions[k], atol=atol) for k, r in enumerate(kept) if r is None
    )
    if moved or any(w.startswith(BOARD_WHY) for w in joint.why):
        return list(rows), None
    return kept, again


def _same_direction(row, default: np.ndarray, atol: float = 1e-5) -> bool:
    """row (any length; zero: held) points along the unit default direction."""
    d = np.asarray(row, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.max(np.abs(d)) > 0:
        return False
    d = d / np.max(np.abs(d))
    return bool(np.allclose(d / np.linalg.norm(d), default, atol=atol))
