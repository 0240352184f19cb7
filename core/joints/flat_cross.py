"""The flat cross: four rails in one plane, no post (issue 15: non-neighbouring pairs in contact).

Directions +x, +y, -x, -y have a flexible cone contact graph (translation DOF 2).  This partition adds
one contact between an opposite pair: the first rail owns a bar through the node centre into the
opposite rail's cell (walls parallel to its direction: they slide, fixing the pair's relative motion
across it).  The four neighbouring pairs get the held node's cycle teeth (core.joints.held_node) in a
layer above the bar, so the two never meet.  Graph: 4-cycle + one opposite pair, DOF 1.  Lengths in mm.

Layers along the plane's normal a (share of the rail height H, from the node): bar BAR_LAYER, teeth
TOOTH_LAYER; each leaves >= H/5 of rail above and below it.

cnc3 (tool radius R > 0; docs/design.md section 11): the cycle teeth's pockets are blind pockets in the setup
along their cone plane's normal, so their four edges along it are rounds R (the teeth convex R - C); the
bar's slot is a blind slot in the opposite rail and a through groove across the two other rails' wedges,
all cut along the bar's line, so its four edges along the bar are rounds R (the bar convex R - C; sharp
grooves would leave voids beside the bar's rounds, and the nominal parts would not tile).
"""

from __future__ import annotations

import numpy as np

from core.joints.held_node import (
    HeldNode,
    HeldNodeError,
    _mortise,
    _span,
    beam_part,
    cone_cells,
    cycle_teeth,
    style,
)
from core.joints.members import Joint
from core.model.rigidity import translation_dof

BAR_LAYER = (-0.3, -0.1)  # bar's extent along a, share of the rail height
TOOTH_LAYER = (0.1, 0.3)  # cycle teeth's extent along a, share of the rail height
BAR_WIDTH = 0.2  # bar width across its rail, share of the rail width
BAR_REACH = 0.6  # how far the bar enters the opposite cell, share of the rail's half width
COPLANAR = 1e-6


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


def _check_tool(height: float, width: float, min_feature: float, clearance: float, tool_radius: float) -> None:
    """cnc3: the bar (width x its layer) and the teeth's layer, less the clearance, must keep min_feature
    (tau and 2R + C, plus the clearance); one-line HeldNodeError naming the rail section needed."""
    sizes = {"the bar's width": BAR_WIDTH * width, "the bar's height": np.diff(BAR_LAYER)[0] * height}
    sizes["the teeth's height"] = np.diff(TOOTH_LAYER)[0] * height
    what, size = min(sizes.items(), key=lambda kv: kv[1])
    if size - clearance < min_feature:
        share = size / (width if what == "the bar's width" else height)
        raise HeldNodeError(
            f"the rails are too small for a {tool_radius:g} mm tool at the flat cross: {what} would be "
            f"{size - clearance:.3g} mm, below {min_feature:.3g} mm (2R + C and tau, plus the clearance); use "
            f"rails at least {(min_feature + clearance) / share:.4g} mm in section, or a smaller --tool-radius"
        )


def flat_cross_parts(joint: Joint, min_feature: float, clearance: float = 0.0, tool_radius: float = 0.0) -> HeldNode:
    """Split the four rails' union (module docstring); `held` is -1 (no part stays put).

    min_feature: the smallest tooth size (mm; tau plus the clearance; core.joints.held_node.tooth_size).
    clearance: gaps (mm) on every contact, by construction: cells keep clearance/2 off their cone planes,
    teeth and the bar are clearance/2 smaller on each face than their pockets are larger.
    tool_radius: > 0 for the cnc3 process (mm): the teeth's pockets and the bar's slot (blind in the opposite
    rail, a groove across the two others) get rounds of that radius along their setup axes, the teeth and
    the bar convex rounds tool_radius - clearance."""
    d = np.asarray(joint.directions, dtype=float)
    if not is_flat_cross(d):
        raise HeldNodeError("the flat-cross partition takes four rails in one plane, in opposite pairs")
    if joint.node is None:
        raise HeldNodeError("the rails have no common node inside their union; let them cross")
    c = np.asarray(joint.node, dtype=float)
    beams = list(range(4))
    t = {k: d[k] / np.linalg.norm(d[k]) for k in beams}
    axis = np.cross(t[0], next(t[k] for k in beams[1:] if abs(t[0] @ t[k]) < 1 - 1e-9))
    axis /= np.linalg.norm(axis)
    height = {k: _span(joint.frames[k], axis) for k in beams}
    width = {k: _span(joint.frames[k], np.cross(axis, t[k])) for k in beams}
    g = clearance / 2
    if tool_radius > 0:
        _check_tool(min(height.values()), min(width.values()), min_feature, clearance, tool_radius)
    cells = cone_cells(joint.shape, c, t, 4 * joint.shape.bounding_box().diagonal, clearance)
    layer = {k: (TOOTH_LAYER[0] * height[k], TOOTH_LAYER[1] * height[k]) for k in beams}
    received, owned, teeth, cycle = cycle_teeth(
        c,
        t,
        beams,
        width,
        axis,
        {k: (lo + g, hi - g) for k, (lo, hi) in layer.items()},
        min_feature,
        {k: (lo - g, hi + g) for k, (lo, hi) in layer.items()},
        clearance,
        corner_radius=tool_radius,
    )
    p = 0
    q = next(k for k in beams if t[k] @ t[p] < -1 + 1e-9)
    ew = np.cross(axis, t[p])
    bw = BAR_WIDTH * width[p]
    lo, hi = BAR_LAYER[0] * height[p], BAR_LAYER[1] * height[p]
    x0 = -BAR_REACH * width[q] / 2
    frame = (t[p], ew, axis)
    bar = _mortise(c, frame, (x0 + g, -bw / 2 + g, lo + g), (bw, bw / 2 - g, hi - g), tool_radius - clearance)
    slot = _mortise(c, frame, (x0 - g, -bw / 2 - g, lo - g), (bw, bw / 2 + g, hi + g), tool_radius)
    for k in beams:
        if k != p:
            received[k].append(slot)  # it crosses the node: out of every other rail's cell it touches
    owned[p].append(bar)
    parts = [beam_part(cells[k], received[k], owned[k], f"rail {k + 1} ({joint.labels[k]})") for k in beams]
    style(parts, joint)
    edges = cycle + [(p, q)]
    dof = translation_dof(d, edges)
    record = {
        "partition": "flat cross",
        "why": "four rails in one plane in opposite pairs: the cone partition's contact graph (a 4-cycle) "
        "is flexible, so rail 1 also reaches through the node into the opposite rail's cell with a "
        f"bar sliding along its direction (contact graph translation DOF {dof})",
        "held": None,
        "teeth": teeth,
        "bar": {"owner": p + 1, "into": q + 1, "width_mm": bw},
        "tool_round_mm": tool_radius,
        "contact_graph": [[a + 1, b + 1] for a, b in edges],
        "translation_dof": dof,
    }
    return HeldNode(parts, d, -1, edges, dof, record)
