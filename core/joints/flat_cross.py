"""The flat cross: four rails in one plane, no post (issue 15; held by faces, issue 10 item 7).

Directions +t1, +t2, -t1, -t2 (two perpendicular lines of rails) have a flexible cone contact graph
(translation DOF 2).  This partition does without cones: the node (the rails' common block) is cut in three
layers along the plane's normal a (core.joints.plane_layers), each rail keeping its own arm in every layer:

* middle third: the +-t2 rails' tongues, side by side (each takes the half of the node on its own side of
  the t2 line; their wall, normal t1, slides between them: edge t2 / -t2);
* top and bottom thirds: the +-t1 rails' half-laps, each the half of the node on one side of the t1 line,
  +t1 on the +t2 side at the top and on the -t2 side at the bottom (their wall, normal t2, slides: edge t1 /
  -t1).  The faces between the layers (normal a) slide between every t1 rail and every t2 rail, and the
  tongues lie between the laps, so the rails cannot move along a;
* corner blocks at the node's inner corners, each on its owner's arm with one wall of normal
  (t_i + t_j)/sqrt2 that slides along the pair's relative motion and ties the two rails' motions together
  (_layers says which rail owns which, and why).

Contact graph: the 4-cycle of corner blocks plus both opposite pairs, translation DOF 1.  Every wall is
parallel to a and every layer face perpendicular to it: a rail is cut in 3 setups, +a and -a (walls,
floors, rounds R along a at every concave corner) and -t_k (its end face a floor, the layer faces walls).
Lengths in mm.
"""

from __future__ import annotations

import build123d as bd
import numpy as np

from core.joints.held_node import HeldNode, HeldNodeError, _one_solid, _span, style
from core.joints.members import Joint
from core.joints.plane_layers import Layer, layered_solids
from core.model.rigidity import translation_dof

LAYER = 1 / 3  # each layer's share of the rail height
CORNER = 0.4  # a corner block's height s (from its hypotenuse), share of the half width (>= the smallest feature)
COPLANAR = 1e-6
ALIGN = 1e-3  # rails off one height or one centre by more than this share of their section: refused
# the partition's node outline lies this share of the clearance C outside the rails' node (see
# _layers): 1/(2 sqrt2), halfway between (sqrt2 - 1)/2 (the slot clears both arms) and 1/2 (the node's
# region keeps its corner inside the node)
RUN_OUT_GROW = 1 / (2 * np.sqrt(2))


def is_flat_cross(directions) -> bool:
    """Four moving directions in one plane, pairwise opposite (+t1, +t2, -t1, -t2 in some order)."""
    d = np.asarray(directions, dtype=float)
    if len(d) != 4 or not np.all(np.linalg.norm(d, axis=1) > 0):
        return False
    u = d / np.linalg.norm(d, axis=1)[:, None]
    other = next((v for v in u[1:] if np.linalg.norm(np.cross(u[0], v)) > 1e-3), None)
    if other is None:  # all along one line: not a cross (the pipeline refuses the repeats)
        return False
    a = np.cross(u[0], other)
    a /= np.linalg.norm(a)
    if np.any(np.abs(u @ a) > COPLANAR):
        return False
    return all(np.min(u @ u[k]) < -1 + 1e-9 for k in range(4))


def _roles(d: np.ndarray) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
    """([+t1 rail, +t2 rail, -t1 rail, -t2 rail], t1, t2, a): t1 the first rail's direction, a = t1 x
    (the other line), t2 = a x t1; HeldNodeError when the two lines are not perpendicular."""
    t = d / np.linalg.norm(d, axis=1)[:, None]
    e1 = t[0]
    other = next(k for k in range(1, 4) if abs(float(t[k] @ e1)) < 1 - 1e-9)
    if abs(float(t[other] @ e1)) > COPLANAR:
        raise HeldNodeError(
            "the flat cross takes two perpendicular lines of rails; give directions at right angles "
            f"(these meet at {np.degrees(np.arccos(abs(float(t[other] @ e1)))):.4g} degrees)"
        )
    a = np.cross(e1, t[other])
    a /= np.linalg.norm(a)
    e2 = np.cross(a, e1)
    roles = [int(np.argmax(t @ v)) for v in (e1, e2, -e1, -e2)]
    return roles, e1, e2, a


def _node_frame(joint: Joint, roles: list[int], e1, e2, a) -> tuple[np.ndarray, float, float, float]:
    """(origin, hx, hy, height): the node's centre (the rails' centre lines' crossing, at mid height), its
    half extents along t1 (the t2 rails' half width) and t2, and the rails' height (mm); HeldNodeError for
    rails of different heights, or whose centre lines miss one point."""
    f = [joint.frames[k] for k in roles]
    heights = [_span(fr, a) for fr in f]
    tol = ALIGN * min(_span(fr, e) for fr, e in zip(f, (e2, e1, e2, e1)))
    mids = [float(fr.center @ a) for fr in f]
    off1 = [float(f[k].center @ e1) for k in (1, 3)]  # the t2 rails' centres across their line
    off2 = [float(f[k].center @ e2) for k in (0, 2)]
    if np.ptp(heights) > tol or np.ptp(mids) > tol or np.ptp(off1) > tol or np.ptp(off2) > tol:
        raise HeldNodeError(
            "the flat cross takes four rails of one height whose centre lines cross in one point; "
            "align the rails (same height and level, each line's two rails on one centre line)"
        )
    origin = off1[0] * e1 + off2[0] * e2 + mids[0] * a
    hx = min(_span(f[k], e1) for k in (1, 3)) / 2
    hy = min(_span(f[k], e2) for k in (0, 2)) / 2
    return origin, hx, hy, float(min(heights))


def _corner(h: float, tool_radius: float) -> float:
    """A corner block's height s (mm): CORNER of the half width h, less where its round at the far vertex
    (2 s from the inner corner, on the rail's end) would reach the laps' rounds at the node's centre line
    (R + R tan 22.5 deg, plus 1 mm): they lie above and below it, and would hide it from both faces' tools."""
    return min(CORNER * h, (h - tool_radius * (1 + np.tan(np.pi / 8)) - 1.0) / 2)


def _check_sizes(hx: float, hy: float, height: float, corner: float, min_feature: float, tool_radius: float) -> None:
    """Every lap, tongue, layer and corner block at least min_feature (which includes the clearance they lose);
    one-line HeldNodeError naming the rail section needed."""
    sizes = {
        "a layer (a third of the rail height)": LAYER * height,
        "a lap's root beside its corner block": min(hx, hy) - corner,
        "a corner block": corner,
    }
    what, size = min(sizes.items(), key=lambda kv: kv[1])
    if size < min_feature - 1e-9:
        raise HeldNodeError(
            f"the rails are too small for the flat cross: {what} would be {size:.3g} mm, below "
            f"{min_feature:.3g} mm (tau, and 2R + C for a tool, plus the clearance); use rails at least "
            f"{2 * (2 * min_feature + tool_radius * (1 + np.tan(np.pi / 8)) + 1.0):.4g} mm wide and {min_feature / LAYER:.4g} mm high, or a smaller "
            "--tool-radius / --min-thickness"
        )


def _rot(poly):  # 180 degrees about the node: the rails of each line swap
    return [(-x, -y) for x, y in poly]


def _layers(hx: float, hy: float, m: float, s: float, far: float) -> list[Layer]:
    """The three layers (bottom, middle, top; module docstring) in local coordinates (x along t1, y along
    t2, z along a from mid height), regions in role order (+t1, +t2, -t1, -t2); `far` lies beyond the shape.

    Outside the node each rail owns the wedge beyond its end of the node, between the diagonal rays from
    the rails' inner corners, so no region boundary runs along a rail's own side face (a clearance would
    skim it).  A corner block is the triangle (corner, corner - s (1, 1), corner - 2 s (1, 0)) about an
    inner corner, turned to it: its hypotenuse lies on its owner's arm, its leg on the diagonal is a mitre
    (it separates) and the other leg, normal (t_i + t_j)/sqrt2, slides.  The block of pair (i, j) (j after
    i counterclockwise) is j's with i inside it at the top (the t2 rails' blocks on the laps) and in the
    middle (the t1 rails' blocks on the tongues), so each wall keeps j from overtaking i and the walls close
    the cycle with the opposite pairs' (a positive combination of them cancels); at the bottom the t2 rails'
    blocks on the laps hold the middle's two pairs from the other side, and take the corners where a lap
    would end flush with its own arm's side face.

    With a clearance C the caller passes hx, hy grown by RUN_OUT_GROW C (the rails' node stays where it is):
    where a third rail's region holds the node's corner at an inner corner, the two arms' ends (eroded by
    C/2) would be only C/sqrt2 apart across the corner, and the C slot along the diagonal between their
    wedges would cut each a 0.06 mm run-out face.  Grown by d, the arms' ends lie C/2 + d outside the node,
    (C/2 + d) sqrt2 > C apart and clear of the slot (d >= (sqrt2 - 1) C/2); the third rail's region ends
    C/2 - d > 0 inside the node, so its corner stays in the material (no face), and its gap to each arm stays C.
    Where two rails share the corner (a mitre through it) the slot runs straight out between them."""
    wedge1 = [(hx + far, -hy - far), (hx + far, hy + far)]  # +t1's wedge, counterclockwise after its inner edge
    wedge2 = [(hx + far, hy + far), (-hx - far, hy + far)]
    lap = [(hx, 0.0), (hx, -hy), *wedge1, (hx - s, hy - s), (hx - 2 * s, hy), (-hx, hy), (-hx, 0.0)]
    block = [(-hx, hy), (hx - 2 * s, hy), (hx - s, hy - s), *wedge2]  # +t2: its wedge and the block at (hx, hy)
    top = [lap, block, _rot(lap), _rot(block)]
    beside = [*wedge1, (hx, hy), (hx, 2 * s - hy), (hx - s, s - hy)]  # +t1: its wedge and the block at (hx, -hy)
    tongue = [(-hx, -hy), (-hx - far, -hy - far), (hx + far, -hy - far), (hx - s, s - hy), (hx, 2 * s - hy)]
    tongue += [(hx, hy), (0.0, hy), (0.0, -hy)]  # -t2: its wedge and the node's +t1 half, less the block
    middle = [beside, _rot(tongue), _rot(beside), tongue]
    half = [*wedge1, (hx, hy), (hx, 0.0), (-hx, 0.0), (-hx, -hy), (hx - 2 * s, -hy), (hx - s, s - hy)]
    foot = [(-hx, -hy), (-hx - far, -hy - far), (hx + far, -hy - far), (hx - s, s - hy), (hx - 2 * s, -hy)]
    bottom = [half, _rot(foot), _rot(half), foot]  # +t1 the node's -t2 half, less -t2's block at (hx, -hy)
    return [Layer((-far, -m), bottom), Layer((-m, m), middle), Layer((m, far), top)]


def flat_cross_parts(joint: Joint, min_feature: float, clearance: float = 0.0, tool_radius: float = 0.0) -> HeldNode:
    """Split the four rails' union (module docstring); `held` is -1 (no part stays put).

    min_feature: the smallest tooth size (mm; tau plus the clearance; core.joints.held_node.tooth_size).
    clearance: gaps (mm) on every contact, by construction (core.joints.plane_layers).
    tool_radius: > 0 for the cnc3 process (mm): every concave corner along a inside the rails is a round of
    that radius, its mate a convex round (R -+ C/2 with a clearance); node.setups gives each rail's 3 setups."""
    d = np.asarray(joint.directions, dtype=float)
    if not is_flat_cross(d):
        raise HeldNodeError("the flat-cross partition takes four rails in one plane, in opposite pairs")
    roles, e1, e2, a = _roles(d)
    origin, hx, hy, height = _node_frame(joint, roles, e1, e2, a)
    corner = _corner(min(hx, hy), tool_radius)
    _check_sizes(hx, hy, height, corner, min_feature, tool_radius)
    far = 4 * joint.shape.bounding_box().diagonal

    def inside(x: float, y: float) -> bool:  # strictly inside the rails' section (not a cross's inner corner)
        eps = 1e-9 * far
        return bool(abs(x) < far / 2 and abs(y) < far / 2 and (abs(x) < hx - eps or abs(y) < hy - eps))

    plane = bd.Plane(origin=tuple(origin), x_dir=tuple(e1), z_dir=tuple(a))
    grow = RUN_OUT_GROW * clearance  # the node outline the partition is drawn on (_layers)
    layers = _layers(hx + grow, hy + grow, LAYER * height / 2, corner, far)
    prisms = layered_solids(layers, tool_radius, clearance, inside, plane)
    parts: list = [None] * 4
    with bd.SkipClean():  # the prisms' faces stay as layered_solids made them (split by layer, walls merged)
        for r, k in enumerate(roles):
            parts[k] = _one_solid(joint.shape.intersect(prisms[r]), f"rail {k + 1} ({joint.labels[k]})")
    style(parts, joint)
    p1, p2, m1, m2 = roles
    edges = [(p1, p2), (p2, m1), (m1, m2), (m2, p1), (p1, m1), (p2, m2)]
    dof = translation_dof(d, edges)
    t = d / np.linalg.norm(d, axis=1)[:, None]
    blocks = [
        {"pair": [i + 1, j + 1], "owner": j + 1 if i in (p1, m1) else i + 1, "width_mm": corner * np.sqrt(2)}
        | {"depth_mm": corner, "height_mm": LAYER * height}
        for i, j in edges[:4]
    ]
    record = {
        "partition": "flat cross",
        "why": "four rails in one plane in opposite pairs: the cone partition's contact graph (a 4-cycle) is "
        "flexible, so the node is cut in three layers: the t2 rails' tongues in the middle third, the t1 rails' "
        "half-laps above and below, and per neighbouring pair a corner block whose wall slides along the "
        f"pair's relative motion (contact graph translation DOF {dof})",
        "held": None,
        "layers_mm": [[-height / 2, -LAYER * height / 2], [-LAYER * height / 2, LAYER * height / 2]]
        + [[LAYER * height / 2, height / 2]],
        "teeth": blocks,
        "tool_round_mm": tool_radius,
        "contact_graph": [[i + 1, j + 1] for i, j in edges],
        "translation_dof": dof,
    }
    setups = [[a, -a, -t[k]] for k in range(4)]
    return HeldNode(parts, d, -1, edges, dof, record, setups=setups)
