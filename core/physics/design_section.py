"""The "stability" section of a design: how the designed parts stand, and the ranking of candidates by it.

A design has no support of its own, so one is chosen the way it would stand in use: held parts (zero
directions) when there are any; else the floor under its lowest points when the whole assembly can stand
there (its centre of mass above the convex hull of its floor points); else it sits on a stand, i.e. the
part with the lowest point is held (a sphere cannot stand on a floor, but it can come apart on a stand).
"""
from __future__ import annotations

from typing import Any

import numpy as np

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


def stands_on_floor(solids, up: np.ndarray) -> bool:
    """Is the centre of mass of all parts above the convex hull of their floor points?"""
    import shapely
    from build123d import CenterOf

    lo = np.min([tuple(s.bounding_box().min) for s in solids], axis=0)
    hi = np.max([tuple(s.bounding_box().max) for s in solids], axis=0)
    length = float(np.linalg.norm(hi - lo))
    hulls, _ = floor_contacts(solids, up, length)
    pts = np.vstack(hulls)
    vols = np.array([s.volume for s in solids])
    com = (vols[:, None] * np.array([tuple(s.center(CenterOf.MASS)) for s in solids])).sum(axis=0) / vols.sum()
    u = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(up, u)
    hull = shapely.MultiPoint(np.column_stack([pts @ u, pts @ v])).convex_hull
    return bool(hull.buffer(GROUND_REL_TOL * length).covers(shapely.Point(com @ u, com @ v)))


def _lowest_part(solids, up: np.ndarray) -> int:
    from core.realize.motion_check import triangulate

    return int(np.argmin([float((triangulate(s, 1e-2 * max(s.bounding_box().diagonal, 1e-9))[0] @ up).min())
                          for s in solids]))


def design_stability(solids, directions, up, friction: float, gap: float, floor: bool = True
                     ) -> tuple[StabilityReport, str]:
    """(the report, the support in words) for designed parts; floor=False skips the floor (for the tilt
    range of the joint itself: a frictionless floor lets any tilt slide the whole assembly)."""
    up = unit_up(up)
    d = None if directions is None else np.asarray(directions, dtype=float)
    if d is not None and np.any(np.linalg.norm(d, axis=1) < 1e-12):
        return stability(solids, d, up=up, friction=friction, gap=gap), "held parts (zero directions)"
    if floor and stands_on_floor(solids, up):
        return stability(solids, d, up=up, ground=True, friction=friction, gap=gap), "floor"
    low = _lowest_part(solids, up)
    report = stability(solids, d, up=up, held=[low], friction=friction, gap=gap)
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
    keys = ("support", "up", "friction", "holds", "min_friction", "stable_without_friction", "energy_slope",
            "tilt_margin_deg", "max_play_rotation_deg", "max_play_translation_mm")
    return {k: sec.get(k) for k in keys}


def summary_line(sec: dict[str, Any]) -> str:
    """One line for the CLI summary."""
    slope = sec["energy_slope"]
    tail = "" if slope is None else f", energy slope {slope:.6g} per mm of the design's motion"
    if slope is not None and slope < 0:
        tail += (" (gravity drives the motion, but the support blocks it)"
                 if sec["checks"].get("motion_blocked_by_support") else " (gravity drives the disassembly)")
    return f"stability (up {tuple(round(x, 3) for x in sec['up'])}, {sec['support']}): {verdict_line(sec)}{tail}"


def choose(valid: list[tuple], evaluate) -> tuple:
    """The valid candidate to keep, with its stability section appended.

    valid: (rank, model, realization, report, nominal, reason) tuples in kinematic rank order;
    evaluate(parts) -> (StabilityReport, support).  One candidate: it is kept.  Several (ranking asked for):
    the first by rank_key, ties keeping the kinematic order; every candidate's verdict goes into the section."""
    scored = []
    for cand in valid:
        report, support = evaluate(list(cand[2].parts))
        scored.append((rank_key(report), cand, section(report, support)))
    best = min(range(len(scored)), key=lambda k: scored[k][0])
    _, cand, sec = scored[best]
    if len(scored) > 1:
        sec["ranked"] = [{"candidate": c[0], "holds": s["holds"], "min_friction": s["min_friction"]}
                         for _, c, s in scored]
    return (*cand, sec)
