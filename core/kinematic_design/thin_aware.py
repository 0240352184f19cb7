"""A cone centre whose bare cone faces leave no thin material (docs/design.md section 7, "Cone centres
chosen against thin material").

The cone planes all pass through the centre C and their orientations come from the directions, so C
alone decides where they meet the input's surface.  Around the sphere rule's C (deepest point near the
centroid) they often graze it: a diagonal plane of octa6 runs 0.25 mm beside a house's vertical edge
(two 45 deg wedges 60 mm long), tetra4's planes through a torus's tube cut its far side at a glancing
angle, a cow's legs are sliced lengthwise.  Teeth cannot repair that (the realization's pre-screen
refuses every candidate with "cone faces made it"), so the centre is chosen before the kinematic
search: when the bare cones around the rule's C clearly break the thin rule (the pre-screen's test,
core.realize.thin_prescreen.bare_cones_fail), other centres from the rule's own grid are tried in the
rule's order, spread at least SPACING of the diagonal apart, and the first whose bare cones leave
at most TARGET of excess thin area wins (else the least thin one, if it is not a clear failure).
A centre that passes is never moved, so designs whose cones were fine stay identical.  Lengths in mm.
"""

from __future__ import annotations

import time

import numpy as np

from core.model import sphere as sphere_rule
from core.model.cones import ConePartition, cone_partition
from core.model.shape_probe import ShapeProbe

MAX_TRIES = 6  # centres tried after the rule's (each a mesh split of the input and the rule, 0.3-3 s)
DEPTH_FLOOR = 0.4  # a centre must lie at least this share of the grid's deepest point inside the shape
AXIS_SAMPLES = 201  # points sampled along an axis of revolution (the rule's grid has 14 a side)
SPACING = 0.06  # tried centres are at least this share of the bounding-box diagonal apart
TARGET = 0.01  # excess thin share (fraction of a part's area) of the bare cones that ends the search:
# half the rule's 2 points, leaving room for the strips the teeth add


def _bare_excess(solid, base: ConePartition, centre, tau: float) -> tuple[float, bool]:
    """(worst part's excess thin share, clear failure) of the bare cone faces around `centre` (mm)."""
    from core.realize.thin_prescreen import bare_cones

    pre = bare_cones(solid, base, centre, tau)
    worst = pre.report.worst
    return (0.0 if worst is None else float(worst.excess)), pre.fails


def _spread(points: np.ndarray, first: np.ndarray, spacing: float, limit: int) -> list[np.ndarray]:
    """Up to `limit` of `points` (kept in their order) at least `spacing` mm from `first` and each other."""
    kept: list[np.ndarray] = []
    for p in points:
        if len(kept) >= limit:
            break
        if np.linalg.norm(p - first) >= spacing and all(np.linalg.norm(p - q) >= spacing for q in kept):
            kept.append(p)
    return kept


def thin_aware_centre(
    solid, probe_shape, directions, min_thickness=None, *, sphere=None, protect=None
) -> tuple[object, dict | None]:
    """The sphere override to design with (the caller's `sphere`, a centre in mm, or None for the
    sphere rule's) and the search's log for design.json["centre_search"] (None when not searched:
    the caller gave a centre, or protected regions, whose own centre rule then applies).

    solid: the input (build123d Solid, the thin rule's reference); probe_shape: what the kinematic
    stage probes (the solid, or a mesh input's triangles); directions: (K, 3) checked directions;
    min_thickness: tau in mm (None: 2 % of the bounding-box diagonal)."""
    if sphere is not None or protect:
        return sphere, None
    from core.fabrication.thickness import MAX_EXCESS, default_tau

    t0 = time.perf_counter()
    probe = ShapeProbe.from_any(probe_shape)
    tau = default_tau(solid.bounding_box().diagonal) if min_thickness is None else float(min_thickness)
    rule = sphere_rule.reference_sphere(probe).center
    base = cone_partition(directions, rule)  # the contact graph does not depend on the centre
    excess, fails = _bare_excess(solid, base, rule, tau)
    log: dict = {"rule_centre": rule.tolist(), "rule_excess": excess, "tried": []}
    chosen = None
    if fails:
        pts, _ = sphere_rule.candidate_centres(probe)
        depth = sphere_rule.inscribed_depth(probe, pts)
        floor = DEPTH_FLOOR * depth.max()
        deep = pts[depth >= floor]
        # nearest the centroid first (near a body's middle); a body of revolution's own axis before them:
        # there the cone planes are meridians and meet the surface square
        deep = deep[np.argsort(np.linalg.norm(deep - probe.centroid, axis=1), kind="stable")]
        axial = _axis_centres(probe, floor, log)
        best = (excess, None)
        for c in _spread(np.vstack([axial, deep]), rule, SPACING * probe.diagonal, MAX_TRIES):
            e, f = _bare_excess(solid, base, c, tau)
            log["tried"].append({"centre": c.tolist(), "excess": e, "clear_failure": f})
            if len(axial) and np.any(np.all(axial == c, axis=1)):
                log["tried"][-1]["on_axis"] = True
            if not f and e < best[0]:
                best = (e, c)
            if e <= TARGET:
                break
        chosen = best[1]
        if chosen is None:
            chosen = _hole_centre(solid, probe, base, tau, log)
    elif excess > MAX_EXCESS:  # not a clear failure, yet the bare cones alone break the rule
        chosen = _edge_centre(solid, probe, base, rule, tau, log)
    log["centre"] = None if chosen is None else chosen.tolist()
    log["seconds"] = time.perf_counter() - t0
    return chosen, log


def _axis_centres(probe: ShapeProbe, floor: float, log: dict) -> np.ndarray:
    """(N, 3) points of the input's axis of revolution (core.model.revolution) inside it at least `floor`
    mm deep, best sphere-rule score first; none when it has no such axis (an axis found goes to the log)."""
    from core.model.revolution import revolution_axis

    axis = revolution_axis(probe)
    if axis is None:
        return np.zeros((0, 3))
    log["revolution_axis"] = {"point": axis.point.tolist(), "direction": axis.direction.tolist()}
    lo, hi = probe.bbox
    corners = np.array([[(lo, hi)[b >> k & 1][k] for k in range(3)] for b in range(8)])
    t = (corners - axis.point) @ axis.direction
    ts = np.linspace(t.min(), t.max(), AXIS_SAMPLES)
    pts = axis.point + ts[:, None] * axis.direction
    depth = sphere_rule.inscribed_depth(probe, pts)
    keep = depth >= floor
    pts, depth = pts[keep], depth[keep]
    return pts[np.argsort(-sphere_rule.rule_score(probe, pts, depth), kind="stable")]


def _edge_centre(solid, probe: ShapeProbe, base: ConePartition, rule, tau: float, log: dict) -> np.ndarray | None:
    """The centre whose cone planes pass through the concave edges they run beside (core.kinematic_design.
    edge_snap: a beam node's planes crossing a beam's face a few mm beside the edge where it meets its
    neighbour), when its bare cones leave at most TARGET of excess; else None."""
    from core.kinematic_design.edge_snap import snapped_centre

    c, pairs = snapped_centre(solid, probe, base, rule, tau)
    if c is None:
        return None
    e, f = _bare_excess(solid, base, c, tau)
    log["tried"].append({"centre": c.tolist(), "excess": e, "clear_failure": f, "onto_edges": pairs})
    return c if e <= TARGET else None


def _hole_centre(solid, probe: ShapeProbe, base: ConePartition, tau: float, log: dict) -> np.ndarray | None:
    """The ring's own centre when no centre inside the solid will do: its volume centroid, when that lies in
    a hole (outside the solid, inside its bounding box), if the bare cones around it with their separating
    steps keep the thin rule (core.realize.thin_steps.bare_plan); else None.  A plane through a point of a
    tube always runs nearly along the tube somewhere (tetra4's six normals: one within 16 deg of any
    horizontal tube axis), while planes through the hole only cross the tube (at >= 45 deg for tetra4's
    tilted planes, square for its vertical ones), which steps repair."""
    from core.fabrication.thickness import MAX_EXCESS
    from core.realize.thin_steps import bare_plan

    c = np.asarray(probe.centroid, dtype=float)
    if not sphere_rule.in_hole(probe, c):
        return None
    part = ConePartition(base.directions, c, list(base.pairs))
    plan = bare_plan(solid, part, tau)
    stepped = plan.stepped_excess
    ok = not plan.bare_fails or (stepped is not None and stepped <= MAX_EXCESS)
    log["tried"].append(
        {
            "centre": c.tolist(),
            "excess": plan.bare_excess,
            "clear_failure": plan.bare_fails,
            "in_hole": True,
            "steps": len(plan.steps),
            "stepped_excess": stepped,
        }
    )
    return c if ok else None


def centre_summary(log: dict | None) -> list[str]:
    """The CLI summary's line about the centre search (none when the rule's centre was kept unsearched)."""
    if not log or not log["tried"]:
        return []
    where = (
        "kept the rule's"
        if log["centre"] is None
        else "moved to [" + ", ".join(f"{x:.4g}" for x in log["centre"]) + "]"
    )
    best = min(t["excess"] for t in log["tried"])
    return [
        f"cone centre: {where} (the rule's cone faces left {100 * log['rule_excess']:.1f} % of a part thin; "
        f"{len(log['tried'])} other centre(s) tried, least {100 * best:.1f} %)"
    ]
