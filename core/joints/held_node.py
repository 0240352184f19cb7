"""Held nodes: a partition beyond cones for a held member with beams around it (issue 15).

When a member is held (zero direction) and its zero lies strictly inside the convex hull of the beam
directions (a post with beams on all sides), the cone partition gives it no cell.  This construction
does without one:

* H (the held part) = the held member minus one mortise per beam: the tenon section (TENON x the beam's
  height along the post axis, TENON x the post's width across the beam) swept from the node centre c
  along t_i through the post.  Its walls are parallel to t_i, so beam i can only slide along t_i
  relative to H (edge H - i of the contact graph).
* The beams share (shape - H), split by the cone partition of the BEAM directions only around c.
* Each neighbouring beam pair (i, j) gets one tooth on its cone plane inside the post: a box with walls
  along u = t_i + t_j and the post axis (both perpendicular to t_i - t_j, so they slide), owned by the
  beam after i counterclockwise about the post axis and poking into i's cell.  It lies inside the
  owner's mortise, so the owner pulls it out through its own mortise.  The 4-cycle of teeth with the
  mortises is rigid (core.model.rigidity.translation_dof == 1); the realized B-rep is verified by
  core.verify like every design.

Sizes keep the thin rule by construction (tooth_size: thirds of each interface, all >= min_feature).
Beams at two heights: the teeth live in the layer between the two pairs' tenons, which every mortise
reaches (docs/design.md section 11).  Clearance and the cnc3 tool's rounds are made by construction too
(held_node_parts).

Housed beams: when the beams leave the held member on one side (it has a cone cell: a corner post with
two beams), each beam is housed with its full section from its own end, not a half-size tenon from c: the
housings' walls are the beam's own faces and the post's faces, and the beams meet each other only inside
the post (their cone plane and the tooth: the lock, which needs walls across their relative motion).

Supported: one held member whose long axis a is perpendicular to every beam direction (level beams at one
or two heights; each beam's section centred on the post's axis).  Lengths in mm.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import build123d as bd
import numpy as np

from core.errors import InputError
from core.joints.members import Joint
from core.joints.plane_layers import corner_round
from core.model.cones import cone_partition, has_cell
from core.model.rigidity import translation_dof

TENON = 0.5  # tenon section / beam height (along the post axis) and / post width (across the beam)
TOOTH_DEPTH = 0.97  # tooth depth in thirds of the interface length (< 1: the tooth stays in the owner's channel)
PERPENDICULAR = 1e-6  # |t_i . a| below this: the beam is perpendicular to the post axis
AXIS_TOL = 1e-3  # a beam centre this share of the post length off the node's height: not at one height


class HeldNodeError(InputError):
    """Members that the held-node partition cannot make (no held member, beams off the post's plane)."""


@dataclass
class HeldNode:
    """A realized partition beyond cones: parts in member order (H at index `held`, -1 if none) and its graph."""

    parts: list[bd.Solid]
    directions: np.ndarray
    held: int
    edges: list[tuple[int, int]]
    dof: int
    record: dict[str, Any] = field(default_factory=dict)
    setups: list | None = None  # cnc3 tool axes per part when the partition chooses them (else held_setups)
    dogbones: list | None = None  # per part, the dogbones it got (records), when the partition makes any
    # the exact tiling the checks compare against, when the parts lack what no clearance explains (a board
    # joint's dogbones, housed beams' rounded arrises); None: the parts are the nominal ones
    nominal_parts: list[bd.Solid] | None = None


def needs_held_node(directions) -> bool:
    """A held part (zero direction) that the cone partition leaves without a cell."""
    d = np.asarray(directions, dtype=float)
    return any(not np.any(row) and not has_cell(d, i) for i, row in enumerate(d))


def houses_beams(joint: Joint) -> bool:
    """One held member that HAS a cone cell, with two or more beams all perpendicular to its long axis (a
    corner post with level beams): the held node houses the beams, so the interfaces lie on the members'
    faces instead of cone planes through the post (a cone cell would give a beam a strip along the post)."""
    d = np.asarray(joint.directions, dtype=float)
    held = [k for k, row in enumerate(d) if not np.any(row)]
    if len(held) != 1 or len(d) < 3 or not has_cell(d, held[0]):
        return False
    pf = joint.frames[held[0]]
    axis = pf.axes[int(np.argmax(pf.half))]
    return all(abs(float(row @ axis)) <= PERPENDICULAR * np.linalg.norm(row) for row in np.delete(d, held[0], 0))


def _half_space(c: np.ndarray, n: np.ndarray, size: float) -> bd.Solid:
    """The box {x : 0 <= n.(x - c) <= size, |in-plane| <= size}: the half space n.(x - c) >= 0 near c."""
    n = n / np.linalg.norm(n)
    xd = np.cross(n, np.eye(3)[np.argmin(np.abs(n))])
    xd /= np.linalg.norm(xd)
    yd = np.cross(n, xd)
    corner = c - size * xd - size * yd
    return bd.Solid.make_box(2 * size, 2 * size, size, bd.Plane(origin=tuple(corner), x_dir=tuple(xd), z_dir=tuple(n)))


def _oriented_box(c: np.ndarray, axes: tuple[np.ndarray, np.ndarray, np.ndarray], lo, hi) -> bd.Solid:
    """The box c + sum_k x_k axes[k], lo[k] <= x_k <= hi[k] (axes orthonormal, right-handed)."""
    e0, _, e2 = axes
    corner = c + sum(lo[k] * axes[k] for k in range(3))
    return bd.Solid.make_box(
        *(np.asarray(hi) - np.asarray(lo)), bd.Plane(origin=tuple(corner), x_dir=tuple(e0), z_dir=tuple(e2))
    )


def _mortise(c: np.ndarray, axes, lo, hi, radius: float) -> bd.Solid:
    """The mortise box (_oriented_box); with radius > 0 its four edges along axes[0] (the beam's direction)
    are rounds of that radius: what a flat end mill of that radius leaves cutting it along the beam."""
    box = _oriented_box(c, axes, lo, hi)
    if radius <= 0:
        return box
    along = [e for e in box.edges() if abs(float(np.dot(tuple(e.tangent_at(0.5)), axes[0]))) > 1 - 1e-9]
    return box.fillet(radius, along)


def _shape(result) -> bd.Shape:
    """A boolean's result as one shape (build123d may return a ShapeList of solids)."""
    if isinstance(result, bd.ShapeList):
        return result[0] if len(result) == 1 else bd.Compound(list(result))
    return result


def _one_solid(shape, what: str) -> bd.Solid:
    shape = _shape(shape)
    solids = shape.solids() if shape is not None else []
    if len(solids) != 1:
        raise HeldNodeError(
            f"the held-node partition made {what} as {len(solids)} solids, not one; the beams "
            "must each enter the held member at the node"
        )
    return solids[0]


def _span(frame, e: np.ndarray) -> float:
    """The member's width along unit e (mm): its oriented box projected on e."""
    return float(2 * frame.half @ np.abs(frame.axes @ e))


def _box_corners(solid: bd.Shape) -> np.ndarray:
    """The 8 corners of the solid's bounding box (mm)."""
    bb = solid.bounding_box()
    return np.array(
        [[x, y, z] for x in (bb.min.X, bb.max.X) for y in (bb.min.Y, bb.max.Y) for z in (bb.min.Z, bb.max.Z)]
    )


def _extent(solid: bd.Solid, c: np.ndarray, e: np.ndarray) -> float:
    """How far the solid reaches from c along unit e (mm), from its bounding-box corners."""
    corners = _box_corners(solid)
    return float(((corners - c) @ e).max())


def cone_cells(rest: bd.Shape, c: np.ndarray, t: dict, size: float, clearance: float = 0.0) -> dict:
    """rest split by the cone partition of the directions t (dict part -> unit vector) around c; with a
    clearance (mm) every cell stays clearance/2 off each of its cone planes (gap: the clearance)."""
    return {k: cone_cell(rest, c, t, size, k, clearance) for k in t}


def cone_cell(rest: bd.Shape, c: np.ndarray, t: dict, size: float, k, clearance: float = 0.0) -> bd.Shape:
    """Part k's cell of cone_cells alone: rest within n.(x - c) >= clearance/2 for each n = the unit
    t_k - t_j.  Level beams' normals share one axis, so their cell is a prism along it (one boolean);
    otherwise one half space after another."""
    normals = [(t[k] - t[j]) / np.linalg.norm(t[k] - t[j]) for j in t if j != k]
    if len(normals) > 1 and np.linalg.matrix_rank(np.array(normals), tol=1e-9) == 2:
        return _shape(rest.intersect(_wedge_prism(c, normals, clearance / 2, size)))
    cell = rest
    for n in normals:
        cell = _shape(cell.intersect(_half_space(c + clearance / 2 * n, n, size)))
    return cell


def _wedge_prism(c: np.ndarray, normals: list[np.ndarray], offset: float, size: float) -> bd.Solid:
    """{x : n.(x - c) >= offset for every n} within size of c, for unit normals perpendicular to one axis:
    the square of half side size across that axis clipped by each half plane (in 2D), extruded 2 size."""
    axis = np.linalg.svd(np.array(normals))[2][-1]
    xd = np.cross(axis, np.eye(3)[np.argmin(np.abs(axis))])
    xd /= np.linalg.norm(xd)
    yd = np.cross(axis, xd)
    poly = [np.array(p, dtype=float) * size for p in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    for n in normals:
        m = np.array([n @ xd, n @ yd])
        poly = _clip_half_plane(poly, m, offset)
    plane = bd.Plane(origin=tuple(c - size * axis), x_dir=tuple(xd), z_dir=tuple(axis))
    face = bd.Face(bd.Wire.make_polygon([plane.from_local_coords(bd.Vector(x, y, 0.0)) for x, y in poly], close=True))
    return bd.Solid.extrude(face, bd.Vector(*(2 * size * axis)))


def _clip_half_plane(poly: list[np.ndarray], m: np.ndarray, offset: float) -> list[np.ndarray]:
    """The convex polygon clipped to m.p >= offset (Sutherland-Hodgman, one edge)."""
    out = []
    for a, b in zip(poly, poly[1:] + poly[:1]):
        da, db = float(m @ a) - offset, float(m @ b) - offset
        if da >= 0:
            out.append(a)
        if da * db < 0:
            out.append(a + (b - a) * da / (da - db))
    if len(out) < 3:
        raise HeldNodeError("the beam directions leave a beam no cone cell at the node; spread them further apart")
    return out


def tooth_size(lam: float, min_feature: float, pair: tuple[int, int]) -> tuple[float, float, float]:
    """(s0, s1, depth) in mm of a cycle tooth on an interface of length lam (mm, from the centre to the edge
    of the owner's channel), each part at least min_feature (tau plus the clearance; issue 15 item 1).

    The interface is cut in thirds: the receiver keeps [0, s0] before the pocket (its wall to the other cone
    plane is s0 thick), the tooth spans [s0, s1], and the receiver keeps lam - s1 beyond it; the depth is
    TOOTH_DEPTH thirds, so s1 + depth < lam keeps the tooth inside the owner's channel."""
    q = lam / 3.0
    if TOOTH_DEPTH * q < min_feature:
        i, j = pair
        raise HeldNodeError(
            f"the tenons at the node are too small for teeth of {min_feature:.3g} mm between members "
            f"{i + 1} and {j + 1} (they leave {TOOTH_DEPTH * q:.3g} mm): the channels they slide in must "
            f"be {3 * min_feature / TOOTH_DEPTH / lam:.2f} times as wide (a held member's mortises "
            "take half its width, at most the beam's), or give a smaller --min-thickness"
        )
    return q, 2.0 * q, TOOTH_DEPTH * q


def _frame_prism(c: np.ndarray, axes, face: bd.Face, n_range: tuple[float, float]) -> bd.Solid:
    """The prism of a face drawn in local (s, z) = (axes[0], axes[2]) coordinates, swept along axes[1] over
    n_range (mm): one extrusion, no boolean."""
    u, n, e3 = axes
    plane = bd.Plane(origin=tuple(c + n_range[0] * n), x_dir=tuple(u), z_dir=tuple(-n))  # its y axis is e3
    return bd.Solid.extrude(plane.from_local_coords(face), bd.Vector(*(n * (n_range[1] - n_range[0]))))


def _corner_fillet(
    c: np.ndarray, axes, corner: tuple[float, float], toward: tuple[int, int], r: float, n_range: tuple[float, float]
) -> bd.Solid:
    """The fillet region at a right-angled corner, swept along axes[1] over n_range (mm): in the plane of
    axes[0] (s) and axes[2] (z), the r x r square from corner towards (sign s, sign z) = toward, minus the
    disc of radius r centred at its far corner (plane_layers.corner_round, extruded).  Added to a concave
    corner it is a round of radius r; removed from a convex one, likewise."""
    (ds, dz), v = toward, np.asarray(corner, dtype=float)
    face, _ = corner_round(v, np.array([ds, 0.0]), np.array([0.0, dz]), r)
    return _frame_prism(c, axes, face, n_range)


def _end_rounded_box(
    c: np.ndarray, axes, s_range: tuple[float, float], n_range, z_end: float, z_far: float, r: float
) -> bd.Solid:
    """The box s_range x n_range x [z_end, z_far] (mm, in axes) with its two edges along axes[1] at z = z_end
    rounds of radius r: one face of lines and two arcs in (s, z), extruded (what box minus two fillet
    regions gives, without the booleans)."""
    (s0, s1), e = s_range, (1.0 if z_far > z_end else -1.0)
    k = r * (1 - np.sqrt(0.5))  # the arcs' midpoints lie this far inside the corners along s and z
    pts = [
        ((s1, z_far), (s1, z_end + e * r), None),
        ((s1, z_end + e * r), (s1 - r, z_end), (s1 - k, z_end + e * k)),
        ((s1 - r, z_end), (s0 + r, z_end), None),
        ((s0 + r, z_end), (s0, z_end + e * r), (s0 + k, z_end + e * k)),
        ((s0, z_end + e * r), (s0, z_far), None),
        ((s0, z_far), (s1, z_far), None),
    ]

    def vec(q) -> bd.Vector:
        return bd.Vector(q[0], q[1], 0.0)

    edges = [
        bd.Edge.make_line(vec(a), vec(b)) if mid is None else bd.Edge.make_three_point_arc(vec(a), vec(mid), vec(b))
        for a, b, mid in pts
    ]
    return _frame_prism(c, axes, bd.Face(bd.Wire(edges)), n_range)


def _beyond(solid: bd.Solid, origin: np.ndarray, normal: np.ndarray) -> float:
    """0 when the solid's bounding box lies in n.(x - origin) >= 0, else a size (mm) of a half space box
    (_half_space) at origin that holds all of the solid's part on that side."""
    corners = _box_corners(solid)
    if float(((corners - origin) @ normal).min()) >= 0:
        return 0.0
    return 2.0 * float(np.linalg.norm(corners - origin, axis=1).max())


def cycle_teeth(
    c: np.ndarray,
    t: dict,
    beams: list[int],
    widths: dict,
    axis: np.ndarray,
    layer: dict,
    min_feature: float,
    pocket: dict | None = None,
    clearance: float = 0.0,
    owner_side: dict | None = None,
    radius: float = 0.0,
    owner_clip: dict | None = None,
):
    """One tooth per neighbouring beam pair (module docstring): (received, owned, records, edges).

    widths[k]: the width (mm) of the channel beam k pulls its teeth out through; layer[k]: the tooth's
    (low, high) along axis from c (mm) for owner k, pocket[k] its pocket's (default: the same);
    min_feature: the smallest tooth size (mm, tooth_size); clearance (mm): the tooth is that much
    narrower and shallower than its pocket (half on each face: the cells keep clearance/2 off the plane).
    owner_side[k] (+1 / -1: owner k's own tenon lies above / below the layer along axis) with radius R > 0
    (the cnc3 tool, beams at two heights): a tooth's ends meet tenons, so its inside corners along the
    setup axis n are rounded: at its owner's end the owner gets concave rounds R and the receiver convex
    R - C about the same axes; at its receiver's end the pocket keeps concave rounds R and the tooth gets
    convex R - C (gap C around every round).  owner_clip[k]: (origin, normal) of the half spaces the owner's rounds are cut to (the half
    spaces of its own tenon beside its pair's: a round ends where the owner's tenon does)."""
    pocket = pocket or layer
    g = clearance / 2
    part = cone_partition(np.array([t[k] for k in beams]), c)
    received: dict[int, list] = {k: [] for k in beams}
    owned: dict[int, list] = {k: [] for k in beams}
    records, edges = [], []
    for a, b in part.pairs:
        i, j = beams[a], beams[b]
        if float(np.cross(t[i], t[j]) @ axis) < 0:
            i, j = j, i  # j is i's counterclockwise successor: j owns the tooth
        n = (t[i] - t[j]) / np.linalg.norm(t[i] - t[j])  # into i's cell
        u = (t[i] + t[j]) / np.linalg.norm(t[i] + t[j])
        e_perp = t[i] - (t[i] @ t[j]) * t[j]
        e_perp /= np.linalg.norm(e_perp)  # across j's channel, towards i
        lam = (widths[j] / 2) / float(u @ e_perp)  # where the plane meets the edge of j's channel
        s0, s1, depth = tooth_size(lam, min_feature, (i, j))
        # the tooth's far corner must stay inside j's channel, or j could not pull it out
        if float((s1 * u + depth * n) @ e_perp) > widths[j] / 2 + 1e-9:
            raise HeldNodeError(
                f"no tooth fits between members {i + 1} and {j + 1} at the node (their directions "
                "are too far from perpendicular for the channel)"
            )
        e3 = np.cross(u, n)

        def along(band):  # (low, high) along axis -> along e3
            return band if float(e3 @ axis) > 0 else (-band[1], -band[0])

        lo, hi = along(layer[j])
        if hi - lo < min_feature:
            raise HeldNodeError(
                f"the tooth between members {i + 1} and {j + 1} would be {hi - lo:.3g} mm high, "
                f"below {min_feature:.3g} mm: make the members taller, or give a smaller "
                "--min-thickness"
            )
        frame = (u, n, e3)
        plo, phi = along(pocket[j])
        tooth = _oriented_box(c, frame, (s0 + g, -g, lo), (s1 - g, depth - g, hi))
        hole = _oriented_box(c, frame, (s0 - g, -g, plo), (s1 + g, depth + g, phi))
        extra_owned, extra_cut = [], []
        if owner_side is not None and radius > 0:  # its ends meet tenons: rounded (docstring)
            e = owner_side[j] * (1 if float(e3 @ axis) > 0 else -1)  # the owner's end along e3
            zo, zr, zpr, zo_p = (hi, lo, plo, phi) if e > 0 else (lo, hi, phi, plo)
            for sig, st, sp in ((1, s1 - g, s1 + g), (-1, s0 + g, s0 - g)):
                fil = _corner_fillet(c, frame, (st, zo), (sig, -e), radius, (-g, depth - g))
                for origin, normal in (owner_clip or {}).get(j, []):
                    reach = _beyond(fil, origin, normal)
                    if reach > 0:  # the round reaches past the owner's tenon: cut to it
                        fil = _shape(fil.intersect(_half_space(origin, normal, reach)))
                if fil is not None and fil.volume > 0:
                    extra_owned.append(fil)
                extra_cut.append(
                    _corner_fillet(c, frame, (sp, zo - e * clearance), (sig, -e), radius - clearance, (-g, depth + g))
                )
            # the tooth convex R - C at its receiver's end, the pocket concave R at its bottom
            tooth = _end_rounded_box(c, frame, (s0 + g, s1 - g), (-g, depth - g), zr, zo, radius - clearance)
            hole = _end_rounded_box(c, frame, (s0 - g, s1 + g), (-g, depth + g), zpr, zo_p, radius)
        received[i].extend([hole] + extra_cut)
        owned[j].extend([tooth] + extra_owned)
        records.append(
            {"pair": [i + 1, j + 1], "owner": j + 1, "width_mm": s1 - s0, "depth_mm": depth, "height_mm": hi - lo}
        )
        edges.append((i, j))
    return received, owned, records, edges


def beam_part(pieces: list, received: list, owned: list, what: str, keep_off: bd.Shape | None = None) -> bd.Solid:
    """A beam's cell (the union of its pieces) plus its own teeth, minus the pockets of the teeth poking
    into it and keep_off (a neighbour grown by the clearance), as one solid: one fuse and one cut.  The
    same as cutting the pockets before adding the teeth, since a beam's teeth lie in its predecessor's cell
    and its pockets in its own (lam/3 or more from the node, more than a tooth is deep: disjoint)."""
    p = pieces[0]
    if len(pieces) + len(owned) > 1:
        p = _shape(p.fuse(*pieces[1:], *owned))
    cuts = received + ([keep_off] if keep_off is not None else [])
    if cuts:
        p = _shape(p.cut(*cuts))
    return _one_solid(_shape(p).clean(), what)


def style(parts: list, joint: Joint) -> None:
    """Each part keeps its member's label and colour."""
    for k, p in enumerate(parts):
        p.label = joint.labels[k]
        if joint.colors[k] is not None:
            p.color = bd.Color(*joint.colors[k])


def _levels(joint: Joint, beams: list[int], c: np.ndarray, axis: np.ndarray, post_len: float):
    """The beams grouped by height along the post axis: a list of (height mm from c, [beam indices]),
    lowest first; beams within AXIS_TOL x the post's length share a level."""
    hs = {k: float((joint.frames[k].center - c) @ axis) for k in beams}
    levels: list[tuple[float, list[int]]] = []
    for k in sorted(beams, key=hs.get):
        if levels and hs[k] - levels[-1][0] <= AXIS_TOL * post_len:
            levels[-1][1].append(k)
        else:
            levels.append((hs[k], [k]))
    return levels, hs


def _slab(c: np.ndarray, axis: np.ndarray, lo: float, hi: float, size: float) -> bd.Solid:
    """The slab lo <= axis.(x - c) <= hi (mm), size wide across."""
    xd = np.cross(axis, np.eye(3)[np.argmin(np.abs(axis))])
    xd /= np.linalg.norm(xd)
    return _oriented_box(c, (xd, np.cross(axis, xd), axis), (-size, -size, lo), (size, size, hi))


def _back_corner(c: np.ndarray, t: dict, beams: list[int], boxes: dict, side: float, size: float):
    """For two perpendicular housed beams: grow -> the post's block behind both housings (mm, side `side`
    shrunk by grow), which the housings leave to the post.  Their cone plane meets the housings' back
    corner at 45 degrees, so without it each beam would end in a 45 degree wedge there (strips thinner than
    tau); with it every beam corner there is 90 or 135 degrees.  None for other beam sets."""
    if len(beams) != 2 or abs(float(t[beams[0]] @ t[beams[1]])) > PERPENDICULAR:
        return None
    a, b = beams
    e3 = np.cross(t[a], t[b])
    sa, sb = boxes[a][1][0], boxes[b][1][0]  # the housings' ends along t_a, t_b (from c)

    def block(grow: float) -> bd.Solid:
        return _oriented_box(
            c, (t[a], t[b], e3), (sa - 1.0, sb - 1.0, -size), (sa + side - grow, sb + side - grow, size)
        )

    return block


def held_node_parts(
    joint: Joint,
    min_feature: float,
    tool_radius: float = 0.0,
    clearance: float = 0.0,
    shared: dict | None = None,
    nominal_only: bool = False,
) -> HeldNode:
    """Split the joint's shape into H and the beams (module docstring); raises HeldNodeError.

    min_feature: the smallest wall, tooth and column the partition may make (mm; tau plus the clearance).
    tool_radius: > 0 for the cnc3 process (mm): each mortise is cut along its beam by a flat end mill of
    that radius, so its section is a rectangle with rounds of that radius (the tenons get the same rounds,
    convex), the teeth keep that far from the channel's edge (inside the rounds' reach), and H's faces are
    not merged across mortises (each face is made in one setup: the mortise it belongs to).
    clearance: > 0 (mm): gaps of that size on every contact, by construction: H keeps its exact mortises and
    the beams lose what lies within the clearance of H (the post grown by it minus the mortises shrunk by
    it, rounds R - clearance); beam cells keep clearance/2 off their cone planes, teeth are clearance
    smaller than their pockets, and at two heights the layer's pieces keep the clearance off the other
    height's tenons.
    shared: one dict for the builds of one joint and tool with different clearances (the clearance build and
    the nominal one): the pieces that do not depend on the clearance are made by the first and copied by the
    others (NodeLayout.reuse; docs/design.md section 17.5).
    nominal_only: the nominal parts alone (housed beams keep their square arrises: rounded_arrises), for the
    checks' exact tiling."""
    lay = _layout(joint, min_feature, tool_radius, clearance)
    lay.shared = shared
    hp, rest, keep_off_h = _held_part(lay)
    if len(lay.levels) == 1:
        cells = {k: [cell] for k, cell in cone_cells(rest, lay.c, lay.t, lay.size, clearance).items()}
        group_edges: list[tuple[int, int]] = []
    else:
        cells, group_edges = _cells_two_heights(lay, rest)
    received, owned, teeth, cycle = _teeth(lay)
    h, d = lay.h, lay.d
    edges = [(h, k) for k in lay.beams] + cycle + group_edges
    parts: list[bd.Solid | None] = [None] * len(d)
    parts[h] = hp
    for k in lay.beams:
        parts[k] = beam_part(cells[k], received[k], owned[k], f"beam {k + 1} ({joint.labels[k]})", keep_off_h)
    nominal = None
    arris_volume = 0.0
    if lay.housed and lay.tool_radius > 0 and not nominal_only:
        nominal = list(parts)
        for k in lay.beams:
            parts[k] = rounded_arrises(lay, k, parts[k])
        arris_volume = float(sum(n.volume - p.volume for n, p in zip(nominal, parts)))
        style(nominal, joint)
    style(parts, joint)
    dof = translation_dof(d, edges)
    record = _record(lay, edges, dof, teeth)
    if nominal is not None:
        record["arris_round_mm"] = lay.tool_radius
        record["arris_round_volume_mm3"] = arris_volume
    return HeldNode(parts, d, h, edges, dof, record, nominal_parts=nominal)


def rounded_arrises(lay: NodeLayout, k: int, beam: bd.Solid) -> bd.Solid:
    """Housed beam k with its four long arrises rounded (radius R, about the housing's round axes) from just
    inside the post's face to its end.  Its tenon has the housing's rounds (R - C), so with a square section
    outside, each corner would end at the post's face in a 3 x 3 mm spandrel bearing on the mouth's round (a
    2.1 mm contact region at R = 3); rounded on, the beam leaves the mouth as it lies in it."""
    axes, lo, hi = lay.boxes[k]
    x0 = _extent(lay.joint.members[lay.h].solid, lay.c, lay.t[k]) - 1.0  # inside the post the tenon is rounded
    x1 = _extent(lay.joint.members[k].solid, lay.c, lay.t[k]) + 1.0
    rounded = _mortise(lay.c, axes, (x0, lo[1], lo[2]), (x1, hi[1], hi[2]), lay.tool_radius)
    # the section's own corners only (the housing's box is the beam's section): material of another member
    # that the beam's cell holds beside it keeps its faces
    spandrels = _oriented_box(lay.c, axes, (x0, lo[1], lo[2]), (x1, hi[1], hi[2])).cut(rounded)
    return _one_solid(beam.cut(spandrels), f"beam {k + 1} with rounded arrises")


def _made_once(cache: dict, key, make):
    """make() the first time a key is asked (the caller gets that solid), a fresh deep copy of it as made
    every later time: equal bits as operands of later booleans, but no shared TShape whose tolerances,
    curves or meshes another caller's booleans and checks could change."""
    if key not in cache:
        made = make()
        cache[key] = copy.deepcopy(made)
        return made
    return copy.deepcopy(cache[key])


@dataclass
class NodeLayout:
    """The held node's layout before any boolean (lengths in mm, along the post axis from the node c)."""

    joint: Joint
    d: np.ndarray  # the members' directions (the held one zero)
    h: int  # the held member
    beams: list[int]
    c: np.ndarray  # the node centre
    axis: np.ndarray  # the held member's long axis (unit)
    t: dict[int, np.ndarray]  # each beam's unit direction
    levels: list[tuple[float, list[int]]]  # (height, beams) of each beam height, low first
    min_feature: float
    tool_radius: float
    clearance: float
    band: dict[int, tuple[float, float]]  # each beam's tenon band
    layer: dict[int, tuple[float, float]]  # where each beam's teeth live (its piece of the layer)
    pockets: dict[int, tuple[float, float]]  # where the pockets of those teeth reach
    reach_z: dict[int, tuple[float, float]]  # each mortise's extent along the axis
    gap: tuple[float, float] | None  # two heights: the layer between the heights' tenons
    size: float  # a length beyond the whole joint (half-spaces, slabs)
    housed: bool  # beams on one side of the held member: housed with their full sections (houses_beams)
    widths: dict[int, float] = field(default_factory=dict)  # each mortise's width across its beam
    boxes: dict[int, tuple] = field(default_factory=dict)  # each mortise's (axes, lo, hi) box from c
    corner: Any = None  # housed, two perpendicular beams: grow -> the post's block behind both housings
    shared: dict | None = None  # clearance-independent pieces shared by the builds of one joint (reuse)
    mortises: dict = field(default_factory=dict)  # (k, grow) -> the mortise as made

    def reuse(self, key, make):
        """make() for a piece that does not depend on the clearance, made once per key in self.shared: the
        first build gets it, the others a copy of it as it was made (a copy: neither build's booleans or
        meshes touch the other's solids).  Without self.shared, make()."""
        if self.shared is None:
            return make()
        return _made_once(self.shared, key, make)

    def mortise(self, k: int, grow: float = 0.0) -> bd.Solid:
        """Beam k's mortise grown by `grow` mm across the beam (its rounds too; < 0 shrinks); housed, also
        at its end, within the beam's cone cell and without the post's block behind the housings.  Made
        once per (k, grow); later calls get a copy (the pockets and strips ask for the same ones)."""
        return _made_once(self.mortises, (k, grow), lambda: self._make_mortise(k, grow))

    def _make_mortise(self, k: int, grow: float) -> bd.Solid:
        axes, lo, hi = self.boxes[k]
        m = _mortise(
            self.c,
            axes,
            (lo[0] - (grow if self.housed else 0.0), lo[1] - grow, lo[2] - grow),
            (hi[0], hi[1] + grow, hi[2] + grow),
            self.tool_radius + grow if self.tool_radius > 0 else 0.0,
        )
        if not self.housed:
            return m
        # only within the beam's own cone cell: a housing's sharp end inside the other beam's housing would
        # otherwise leave the beam a sharp edge that its own housing's rounds collide with as it slides out
        m = cone_cell(m, self.c, self.t, self.size, k)
        return _one_solid(m if self.corner is None else m.cut(self.corner(grow)), f"the housing of member {k + 1}")


def _layout(joint: Joint, min_feature: float, tool_radius: float, clearance: float) -> NodeLayout:
    """The node's centre, axis, beam heights, tenon bands and the teeth's layer; HeldNodeError for members
    this partition cannot make.  Tenon bands run along the axis (from c); every tooth lives in one layer
    all four tenons reach."""
    d = np.asarray(joint.directions, dtype=float)
    held = [k for k, row in enumerate(d) if not np.any(row)]
    if len(held) != 1:
        raise HeldNodeError(f"the held-node partition needs exactly one held member, got {len(held)}")
    h = held[0]
    beams = [k for k in range(len(d)) if k != h]
    if joint.node is None:
        raise HeldNodeError("the members have no common node inside their union; let the beams meet the post")
    c = np.asarray(joint.node, dtype=float)
    pf = joint.frames[h]
    axis = pf.axes[int(np.argmax(pf.half))]
    housed = has_cell(d, h)  # beams on one side of the held member: housed with their full sections
    if housed:  # the cone plane between the beams runs through the post's axis (the housings' mid-lines)
        c = pf.center + float((c - pf.center) @ axis) * axis
    t = {k: d[k] / np.linalg.norm(d[k]) for k in beams}
    if any(abs(float(t[k] @ axis)) > PERPENDICULAR for k in beams):
        raise HeldNodeError(
            "the held-node partition takes beams perpendicular to the held member's long axis "
            "(level beams); give such directions"
        )
    levels, hs = _levels(joint, beams, c, axis, _span(pf, axis))
    if len(levels) > 2:
        raise HeldNodeError(
            f"the beams meet the held member at {len(levels)} heights; the held-node partition "
            "takes beams at one or two heights"
        )
    share = 1.0 if housed else TENON
    band = {
        k: (hs[k] - share * _span(joint.frames[k], axis) / 2, hs[k] + share * _span(joint.frames[k], axis) / 2)
        for k in beams
    }
    gap = None
    if len(levels) == 1:
        layer = {k: band[k] for k in beams}
        reach_z, pockets = band, layer
    else:
        low, high = levels[0][1], levels[1][1]
        gap = (max(band[k][1] for k in low), min(band[k][0] for k in high))
        if gap[1] - gap[0] < min_feature:
            raise HeldNodeError(
                f"the tenons of the two beam heights are {gap[1] - gap[0]:.3g} mm apart, below "
                f"{min_feature:.3g} mm: set the second pair further up (1.5 sections is the "
                "gallery's), or give a smaller --min-thickness"
            )
        layer = {k: gap for k in beams}  # the teeth fill the layer between the two heights' tenons
        pockets = dict(layer)
        # a tool's rounds at a mortise's far end stay R beyond the layer, so inside it both pairs' mortises
        # have the same straight section (a cone cell then lies in its own beam's mortise)
        ext = tool_radius
        reach_z = {k: (band[k][0], gap[1] + ext) if k in low else (gap[0] - ext, band[k][1]) for k in beams}
    size = 4 * joint.shape.bounding_box().diagonal
    lay = NodeLayout(
        joint,
        d,
        h,
        beams,
        c,
        axis,
        t,
        levels,
        min_feature,
        tool_radius,
        clearance,
        band,
        layer,
        pockets,
        reach_z,
        gap,
        size,
        housed,
    )
    _mortise_boxes(lay)
    if housed:
        lay.corner = _back_corner(c, t, beams, lay.boxes, min_feature, size)
    return lay


def _mortise_boxes(lay: NodeLayout) -> None:
    """Mortises: the tenon section swept from c along t_i out through the post (at two heights, up or
    down to the teeth's layer too, so that every tenon reaches it).  Fills lay.widths and lay.boxes;
    HeldNodeError when the post's walls beside a mortise or the mortise for the tool would be too thin."""
    joint, h, axis, min_feature, tool_radius = lay.joint, lay.h, lay.axis, lay.min_feature, lay.tool_radius
    pf = joint.frames[h]
    post = joint.members[h].solid
    for k in lay.beams:
        ew = np.cross(axis, lay.t[k])
        if lay.housed:
            width = _span(joint.frames[k], ew)
        else:
            width = min(TENON * _span(pf, ew), _span(joint.frames[k], ew))
        if (_span(pf, ew) - width) / 2 < min_feature:
            raise HeldNodeError(
                f"the held member is too narrow for a mortise of member {k + 1} "
                f"({joint.labels[k]}): its walls beside it would be {(_span(pf, ew) - width) / 2:.3g} mm, "
                f"below {min_feature:.3g} mm; use a held member at least {4 * min_feature:.4g} mm wide "
                "(its mortises take half its width), or a smaller --min-thickness"
            )
        lay.widths[k] = width
        reach = _extent(post, lay.c, lay.t[k]) + 1.0 + 2 * lay.clearance
        rz = lay.reach_z[k]
        # housed: the housing starts at the beam's end
        start = -_extent(joint.members[k].solid, lay.c, -lay.t[k]) if lay.housed else 0.0
        if lay.housed and _extent(post, lay.c, -lay.t[k]) + start < min_feature:
            raise HeldNodeError(
                f"the held member is too short behind member {k + 1} ({joint.labels[k]}): its wall behind "
                f"the housing would be {_extent(post, lay.c, -lay.t[k]) + start:.3g} mm, below {min_feature:.3g} mm; "
                "end the beam further inside the post, or give a smaller --min-thickness"
            )
        if min(width, rz[1] - rz[0]) < 2 * tool_radius + min_feature:
            raise HeldNodeError(
                f"the mortise of member {k + 1} ({joint.labels[k]}) is too small for the tool: "
                f"make its tenon at least 2R + {min_feature:.3g} mm across, or use a smaller tool"
            )
        lay.boxes[k] = ((lay.t[k], ew, axis), (start, -width / 2, rz[0]), (reach, width / 2, rz[1]))


def _held_part(lay: NodeLayout) -> tuple[bd.Solid, bd.Shape, bd.Solid | None]:
    """(H, the rest of the shape, what the beams must keep off H): H is the held member minus its
    mortises; with a clearance the beams keep off the post grown by it minus the mortises shrunk by it."""
    post = lay.joint.members[lay.h].solid
    # H keeps its exact mortises at every clearance (their reach past the post leaves its faces unchanged)
    hp = lay.reuse("held", lambda: _cut_mortises(lay, post))
    rest = lay.reuse("rest", lambda: _shape(lay.joint.shape.cut(hp)))
    keep_off_h = None
    if lay.clearance > 0:
        from core.joints.held_clearance import grown_solid

        keep_off_h = _one_solid(
            grown_solid(post, lay.clearance, "the held member").cut(
                *[lay.mortise(k, -lay.clearance) for k in lay.beams]
            ),
            "the held member grown by the clearance",
        )
    return hp, rest, keep_off_h


def _cut_mortises(lay: NodeLayout, post: bd.Solid) -> bd.Solid:
    """The held member minus its exact mortises."""
    mortises = [lay.mortise(k) for k in lay.beams]
    if lay.tool_radius > 0:
        # one mortise at a time, faces kept apart: the cnc3 checker judges each face in one setup
        with bd.SkipClean():
            hp = post
            for m in mortises:
                hp = _one_solid(hp.cut(m), "the held member")
        return hp
    return _one_solid(post.cut(*mortises), "the held member")


def _cells_two_heights(lay: NodeLayout, rest: bd.Shape) -> tuple[dict, list[tuple[int, int]]]:
    """Each beam's cell (its pieces, fused with its teeth by beam_part) and the extra contact-graph edges at
    two heights.  Between the heights all beams
    share the layer by the cone partition of all their directions; below and above it each height's beams
    share their slab by the cone partition of their own, except in the post outside their mortises (the
    other pair's mortise ends there).  With a clearance, inside the other pair's mortises a layer piece
    stops the clearance short of that pair's slab (lay.layer shrinks to match); teeth span their owner's
    piece, pockets the whole layer."""
    c, axis, t, size, clearance = lay.c, lay.axis, lay.t, lay.size, lay.clearance
    post = lay.joint.members[lay.h].solid
    low, high = lay.levels[0][1], lay.levels[1][1]
    lay_lo, lay_hi = lay.gap or (0.0, 0.0)  # set at two heights

    def in_slab(lo: float, hi: float) -> bd.Shape:  # rest within a slab: the same at every clearance
        return lay.reuse(("slab", lo, hi), lambda: _shape(rest.intersect(_slab(c, axis, lo, hi, size))))

    mid = cone_cells(in_slab(lay_lo, lay_hi), c, t, size, clearance)
    cells: dict[int, list] = {k: [] for k in lay.beams}
    group_edges = []
    for (lo, hi), group, other, trim in (
        ((-size, lay_lo), low, high, (lay_lo, lay_lo + clearance)),
        ((lay_hi, size), high, low, (lay_hi - clearance, lay_hi)),
    ):
        region = in_slab(lo, hi)
        own_m = [lay.mortise(k, -clearance) for k in group]  # the clearance off H also where the other pair's
        # mortise ends beside it (no lip of width C along the wall)
        grown_m = [lay.mortise(k, clearance) for k in group]
        own = _shape(region.cut(_shape(post.cut(*own_m))))  # outside the post, or in the pair's mortises
        in_post = lay.reuse(("post", lo, hi), lambda: _shape(region.intersect(post)))
        strip = _shape(in_post.cut(*grown_m))  # in the post beyond them: the other pair's
        for cut_cells, grp in (
            (cone_cells(own, c, {k: t[k] for k in group}, size, clearance), group),
            (cone_cells(strip, c, {k: t[k] for k in other}, size, clearance), other),
        ):
            for k in grp:
                cells[k].append(cut_cells[k])
        trim_off = None  # what the other pair's layer pieces lose: one solid for both pieces
        if clearance > 0:
            grown = _shape(grown_m[0].fuse(*grown_m[1:])) if len(grown_m) > 1 else grown_m[0]
            trim_off = _shape(_slab(c, axis, *trim, size).intersect(grown))
        for k in other:  # the other pair's layer pieces keep the clearance off this slab's pair
            piece = mid[k] if trim_off is None else _shape(mid[k].cut(trim_off))
            cells[k].append(piece)
            lay.layer[k] = (lay_lo, lay_hi - clearance) if k in low else (lay_lo + clearance, lay_hi)
        if len(group) > 1:
            part = cone_partition(np.array([t[k] for k in group]), c)
            group_edges += [(group[a], group[b]) for a, b in part.pairs]
    pieces = {k: [p for p in ps if p is not None and p.volume > 0] for k, ps in cells.items()}
    return pieces, group_edges


def _teeth(lay: NodeLayout):
    """The cycle of teeth between neighbouring beams (cycle_teeth): (received, owned, tooth records,
    cycle edges).  With a tool the teeth stay R inside the channel, so the mortise's rounds do not reach
    them; at two heights each tooth's owner has its own tenon beyond the layer (above it for the high
    beams) and the teeth keep clearance/2 off the other beams of their height."""
    c, t, clearance = lay.c, lay.t, lay.clearance
    channel = {k: lay.widths[k] - 2 * lay.tool_radius for k in lay.beams}
    one = len(lay.levels) == 1
    sides = None if one else {k: (1 if k in lay.levels[1][1] else -1) for k in lay.beams}
    clip = (
        None
        if one
        else {
            k: [(c + clearance / 2 * (t[k] - t[m]) / np.linalg.norm(t[k] - t[m]), t[k] - t[m]) for m in grp if m != k]
            for _, grp in lay.levels
            for k in grp
        }
    )
    return cycle_teeth(
        c,
        t,
        lay.beams,
        channel,
        lay.axis,
        lay.layer,
        lay.min_feature,
        lay.pockets,
        clearance,
        sides,
        lay.tool_radius,
        clip,
    )


def _record(lay: NodeLayout, edges: list[tuple[int, int]], dof: int, teeth: list) -> dict[str, Any]:
    """The partition's record (design.json "kinematic")."""
    h, labels, levels = lay.h, lay.joint.labels, lay.levels
    where = (
        "at one height"
        if len(levels) == 1
        else f"at two heights {levels[1][0] - levels[0][0]:.4g} mm apart (the tenons reach the layer between them, "
        "where the teeth are)"
    )
    why = (
        "is held with its beams on one side: each beam is housed in it with its full section (the "
        "interfaces lie on the members' faces)"
        if lay.housed
        else "is held and lies inside the convex hull of the beam directions, so the cone partition gives it "
        "no cell; it keeps the node with one mortise per beam"
    )
    return {
        "partition": "held node",
        "why": f"member {h + 1} ({labels[h]}) {why} (beams {where}), the beams share the rest by the cone "
        "partition of their own directions, with one tooth per neighbouring beam pair (contact graph "
        f"translation DOF {dof})",
        "housed": lay.housed,
        "held": h + 1,
        "tenon_share": 1.0 if lay.housed else TENON,
        "heights": len(levels),
        "teeth": teeth,
        "min_feature_mm": lay.min_feature,
        "mortise_round_mm": lay.tool_radius,
        "contact_graph": [[a + 1, b + 1] for a, b in edges],
        "translation_dof": dof,
    }
