"""Joints that hold by their faces: per interface (part pair), how much of the contact slides, and
how narrow its narrowest contact face is (issue #10 item 7, reporting only; lengths mm, areas mm^2).

Computed from the classified contact regions of a `core.verify` report (report.extra["regions"]):
each region is one planar overlap of two parts' faces with its area, its convex-hull vertices and
the class of its worst point (sliding / separating / blocking) under the found or requested motion.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from core.errors import InputError
from core.kinematics.motion import CONTACT_CLASSES

CLASSES = CONTACT_CLASSES


def _plane_coords(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2D coordinates (mm) of points lying in a plane with the given normal."""
    n = normal / np.linalg.norm(normal)
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    return np.column_stack([points @ a, points @ b])


def _cross(a: np.ndarray, b: np.ndarray):
    """z component of the cross product of 2D vectors (b may be (n, 2))."""
    return a[0] * b[..., 1] - a[1] * b[..., 0]


def _hull(p: np.ndarray) -> np.ndarray:
    """Convex hull vertices of 2D points, counter-clockwise (monotone chain)."""
    pts = sorted(map(tuple, np.round(p, 12)))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        out: list = []
        for q in seq:
            while len(out) >= 2 and _cross(np.subtract(out[-1], out[-2]), np.subtract(q, out[-2])) <= 0:
                out.pop()
            out.append(q)
        return out[:-1]

    return np.array(half(pts) + half(reversed(pts)))


def min_width(points: np.ndarray, normal: np.ndarray) -> float:
    """The smallest width (mm) of the convex hull of planar points: over the hull's edges, the
    largest distance of a vertex from the edge's line (the width is attained on an edge).  0 for
    fewer than three distinct points."""
    h = _hull(_plane_coords(np.asarray(points, float), np.asarray(normal, float)))
    if len(h) < 3:
        return 0.0
    best = math.inf
    for k in range(len(h)):
        e = h[(k + 1) % len(h)] - h[k]
        L = float(np.linalg.norm(e))
        if L <= 0:
            continue
        best = min(best, float(np.max(np.abs(_cross(e, h - h[k]))) / L))
    return best


def interface_metrics(report) -> list[dict[str, Any]]:
    """One dict per part pair in contact, in (part_i, part_j) order:

    parts:              [i, j] (0-based part indices, i < j);
    area:               contact area (mm^2); sliding_area, separating_area, blocking_area by class;
    sliding_share:      sliding_area / area (None when the report has no classification);
    regions:            number of planar contact regions;
    min_section_width:  the narrowest contact region's width (mm): the smallest width of a region's
                        convex hull; a tooth whose side or top face is that narrow is that narrow
                        (a non-convex region is measured by its hull, so this can only overstate);
    min_section_area:   the smallest region's area (mm^2).

    report: a MotionReport from core.verify (its extra["regions"])."""
    extra = getattr(report, "extra", None)
    if not isinstance(extra, dict) or "regions" not in extra:
        raise InputError("interface metrics need a report from core.verify (it lists the contact regions)")
    pairs: dict[tuple[int, int], dict[str, Any]] = {}
    for r in extra["regions"]:
        key = (int(r["part_i"]), int(r["part_j"]))
        m = pairs.setdefault(
            key,
            {
                "parts": list(key),
                "area": 0.0,
                **{f"{c}_area": 0.0 for c in CLASSES},
                "classified": True,
                "regions": 0,
                "min_section_width": math.inf,
                "min_section_area": math.inf,
            },
        )
        area = float(r["area"])
        m["area"] += area
        m["regions"] += 1
        cls = r.get("class")
        if cls in CLASSES:
            m[f"{cls}_area"] += area
        else:
            m["classified"] = False
        m["min_section_width"] = min(m["min_section_width"], min_width(np.array(r["points"]), np.array(r["normal"])))
        m["min_section_area"] = min(m["min_section_area"], area)
    out = []
    for key in sorted(pairs):
        m = pairs[key]
        classified = m.pop("classified")
        m["sliding_share"] = m["sliding_area"] / m["area"] if classified and m["area"] > 0 else None
        out.append(m)
    return out
