"""The "stability" section of a design: how the designed parts stand, and the ranking of candidates by it.

A design has no support of its own, so one is chosen the way it would stand in use: held parts (zero
directions) when there are any; else the floor under its lowest points when the whole assembly can stand
there (its centre of mass above the convex hull of its floor points); else it sits on a stand, i.e. the
part with the lowest point is held (a sphere cannot stand on a floor, but it can come apart on a stand).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from core.physics.geometry import PartGeometry
from core.physics.setting import GROUND_REL_TOL, floor_contacts, unit_up
from core.physics.stability import StabilityReport, stability, verdict_line

DEFAULT_UP = (0.0, 0.0, 1.0)
RANK_CANDIDATES = 3  # with ranking asked for, this many valid candidates are built and compared


def check_options(up, friction: float) -> np.ndarray:
    """Validate the stability options early (before any design work): the unit up vector."""
    from core.errors import InputError

    if not np.isfinite(friction) or friction < 0:
        raise InputError(f"--friction must be a number >= 0 (Coulomb mu), got {friction}")
    return unit_up(DEFAULT_UP if up is None else up)


def stands_on_floor(geom: PartGeometry, up: np.ndarray) -> bool:
    """Is the centre of mass of all parts above the convex hull of their floor points?"""
    import shapely

    hulls, _ = floor_contacts(geom, up)
    pts = np.vstack(hulls)
    com = (geom.volumes[:, None] * geom.centroids).sum(axis=0) / geom.volumes.sum()
    u = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(up, u)
    hull = shapely.MultiPoint(np.column_stack([pts @ u, pts @ v])).convex_hull
    return bool(hull.buffer(GROUND_REL_TOL * geom.length).covers(shapely.Point(com @ u, com @ v)))


def _lowest_part(geom: PartGeometry, up: np.ndarray) -> int:
    clouds = geom.floor_clouds(up, GROUND_REL_TOL * geom.length)  # each part's lowest point if it can be the lowest
    return int(np.argmin([float((c @ up).min()) if len(c) else np.inf for c in clouds]))


def design_stability(
    solids, directions, up, friction: float, gap: float, floor: bool = True, contacts=None
) -> tuple[StabilityReport, str]:
    """(the report, the support in words) for designed parts; floor=False skips the floor (for the tilt
    range of the joint itself: a frictionless floor lets any tilt slide the whole assembly).
    contacts: the parts' ContactDetection at this gap when already known (the design's final verify)."""
    up = unit_up(up)
    geom = PartGeometry.of(solids)
    d = None if directions is None else np.asarray(directions, dtype=float)
    common = dict(up=up, friction=friction, gap=gap, contacts=contacts, geometry=geom)
    if d is not None and np.any(np.linalg.norm(d, axis=1) < 1e-12):
        return stability(solids, d, **common), "held parts (zero directions)"
    if floor and stands_on_floor(geom, up):
        return stability(solids, d, ground=True, **common), "floor"
    low = _lowest_part(geom, up)
    report = stability(solids, d, held=[low], **common)
    return report, f"stand: part {low + 1} (the lowest) held"


def rank_key(report: StabilityReport) -> tuple[int, float]:
    """Designs that hold first, then the lower mu* (None: no mu holds, last)."""
    mu = report.min_friction
    return (0 if report.holds else 1, float("inf") if mu is None else mu)


def section(report: StabilityReport, support: str) -> dict[str, Any]:
    """The design.json section: the whole report plus the support used."""
    return {"support": support, **report.to_dict()}


def summary(sec: dict[str, Any]) -> dict[str, Any]:
    """The short form for `design --json`'s summary."""
    keys = (
        "support",
        "up",
        "friction",
        "holds",
        "min_friction",
        "stable_without_friction",
        "energy_slope",
        "tilt_margin_deg",
        "max_play_rotation_deg",
        "max_play_translation_mm",
    )
    out = {k: sec.get(k) for k in keys}
    if "error" in sec:
        out["error"] = sec["error"]
    return out


def summary_line(sec: dict[str, Any]) -> str:
    """One line for the CLI summary."""
    if "error" in sec:
        return f"stability: {sec['error']}"
    slope = sec["energy_slope"]
    tail = "" if slope is None else f", energy slope {slope:.6g} per mm of the design's motion"
    if slope is not None and slope < 0:
        tail += (
            " (gravity drives the motion, but the support blocks it)"
            if sec["checks"].get("motion_blocked_by_support")
            else " (gravity drives the disassembly)"
        )
    return f"stability (up {tuple(round(x, 3) for x in sec['up'])}, {sec['support']}): {verdict_line(sec)}{tail}"


def choose(valid: Sequence[tuple], evaluate) -> tuple:
    """The valid candidate to keep, with its stability section appended.

    valid: (rank, model, realization, report, nominal, reason) tuples in kinematic rank order;
    evaluate(parts, report) -> (StabilityReport, support), report the parts' final MotionReport.  One candidate: it is kept.  Several (ranking asked for):
    the first by rank_key, ties keeping the kinematic order; every candidate's verdict goes into the section."""
    scored = []
    for cand in valid:
        key, sec = _evaluated(evaluate, list(cand[2].parts), cand[3])
        scored.append((key, cand, sec))
    best = min(range(len(scored)), key=lambda k: scored[k][0])
    _, cand, sec = scored[best]
    if len(scored) > 1:
        sec["ranked"] = [
            {"candidate": c[0], "holds": s.get("holds"), "min_friction": s.get("min_friction")} for _, c, s in scored
        ]
    return (*cand, sec)


def _evaluated(evaluate, parts: list, report) -> tuple[tuple[int, float], dict[str, Any]]:
    """(rank_key, section) of one candidate; evaluate(parts, report) -> (StabilityReport, support).  An
    equilibrium that cannot be computed ranks last: the design stands, its section says why."""
    from core.physics.equilibrium import EquilibriumError

    try:
        found, support = evaluate(parts, report)
    except EquilibriumError as exc:
        return (2, float("inf")), {"support": None, "error": f"not computed: {exc}"}
    return rank_key(found), section(found, support)


def planar_section(solids, directions, up, friction: float, gap: float) -> dict[str, Any]:
    """The section `choose` gives one candidate kept without ranking, with the parts' planar contacts at
    `gap` found here.  The section reads only those contacts and their regions, which the final
    verification's detection also holds (its list of touching curved faces aside, which `curved` adds at
    the end), so it can run before or beside that verification: core.pipeline runs it in a side process
    beside the verifications (docs/design.md 17.19)."""
    from core.contacts.planar import detect_contacts

    solids = list(solids)
    detection = detect_contacts(solids, gap=gap, curved=False)

    def evaluate(parts: list, _report) -> tuple[StabilityReport, str]:
        return design_stability(parts, directions, up, friction, gap, contacts=detection)

    return _evaluated(evaluate, solids, None)[1]
