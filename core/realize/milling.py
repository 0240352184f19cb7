"""Rounds for a milling tool of radius r: concave edges between cut faces, and their mating edges.

A milling cutter of radius r cannot make sharp inside corners, so every concave (reflex) edge
between two cut faces gets radius r.  The mating part has a convex edge there (a tooth's side
edge in a hole's corner, a hole's mouth at a tooth's root); with clearance c its faces sit c
from ours, and a round of radius r - c about the same axis keeps the gap exactly c.  Rounding a
convex edge only removes material, so it is done first; a concave round (which adds material)
is kept only where its mating convex round succeeded, so no collision can appear.  Lengths in mm.
"""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.GeomAbs import GeomAbs_Line

from core.realize.attempts import Attempt, CpuBudget
from core.realize.fabrication import interior_angle
from core.geometry.topology import raw_faces, two_face_edges


def line_edges(part: bd.Shape, is_cut: list[bool]) -> list[dict]:
    """Straight edges between two planar cut faces: index in part.edges(), interior angle (deg), line."""
    faces = raw_faces(part)
    out = []
    for k, edge, a, b in two_face_edges(part):
        if not (is_cut[a] and is_cut[b]):
            continue
        ks = [a, b]
        curve = BRepAdaptor_Curve(edge)
        if curve.GetType() != GeomAbs_Line:
            continue
        a, b = curve.Value(curve.FirstParameter()), curve.Value(curve.LastParameter())
        p0, p1 = np.array([a.X(), a.Y(), a.Z()]), np.array([b.X(), b.Y(), b.Z()])
        t = (p1 - p0) / np.linalg.norm(p1 - p0)
        ang = interior_angle(faces, ks, edge, t)
        if ang is None:
            continue
        out.append({"edge": k, "angle_deg": ang, "p0": p0, "p1": p1, "t": t})
    return out


def _mates(a: dict, b: dict, reach: float) -> bool:
    """Parallel lines within `reach` of each other whose segments overlap along the line."""
    if abs(a["t"] @ b["t"]) < 1 - 1e-9:
        return False
    d = b["p0"] - a["p0"]
    if np.linalg.norm(d - (d @ a["t"]) * a["t"]) > reach:
        return False
    s = sorted([0.0, (a["p1"] - a["p0"]) @ a["t"]])
    q = sorted([(b["p0"] - a["p0"]) @ a["t"], (b["p1"] - a["p0"]) @ a["t"]])
    return min(s[1], q[1]) - max(s[0], q[0]) > 1e-9 * max(1.0, s[1] - s[0])


def milling_pairs(
    parts: list[bd.Shape], cut_flags: list[list[bool]], clearance: float, tol: float
) -> tuple[list[dict], list[list[dict]]]:
    """Concave cut edges and, for each, the mating convex edge on another part.

    Returns (pairs, edges): pairs [{"concave": (part, edge), "convex": (part, edge)}], and per
    part its line edges (with angles) as found by line_edges.
    """
    edges = [line_edges(p, f) for p, f in zip(parts, cut_flags)]
    reach = math.sqrt(2.0) * clearance + 10 * tol
    pairs = []
    for p, lst in enumerate(edges):
        for e in lst:
            if e["angle_deg"] <= 180.0 + 1e-6:
                continue
            for q, other in enumerate(edges):
                if q == p:
                    continue
                for f in other:
                    if f["angle_deg"] < 180.0 - 1e-6 and _mates(e, f, reach):
                        pairs.append({"concave": (p, e["edge"]), "convex": (q, f["edge"])})
    return pairs, edges


def mill(
    parts: list[bd.Shape],
    cut_flags: list[list[bool]],
    radius: float,
    clearance: float,
    tol: float,
    time_limit: float,
    budget: float,
) -> tuple[list[bd.Shape], dict]:
    """Round concave cut edges at `radius` and their mates at radius - clearance (see module doc).

    Stage 1 rounds the mating convex edges of every part (radius - c, else half of it); stage 2
    rounds each concave edge at (its mate's achieved radius) + c, on parts re-read after stage 1.
    time_limit / budget: CPU seconds per attempt / for the stage (core.realize.attempts).
    """
    cpu = CpuBudget(budget)
    info: dict = {"radius": radius, "pairs": 0, "convex_rounded": 0, "concave_rounded": 0, "skipped": []}
    if radius <= clearance:
        info["skipped"].append({"reason": f"milling radius {radius} mm is not larger than the clearance"})
        return parts, info
    pairs, edges = milling_pairs(parts, cut_flags, clearance, tol)
    info["pairs"] = len(pairs)
    if not pairs:
        return parts, info
    by_edge = {(p, e["edge"]): e for p, lst in enumerate(edges) for e in lst}
    out = list(parts)
    achieved: dict[int, float] = {}
    # stage 1: convex mates, all parts at once
    convex = {}
    for pr in pairs:
        q, e = pr["convex"]
        convex.setdefault(q, set()).add(e)
    for r in (radius - clearance, 0.5 * (radius - clearance)):
        todo = [q for q in convex if q not in achieved]
        if not todo or cpu.left() <= 0:
            break
        running = {q: Attempt(parts[q], sorted(convex[q]), r, min(time_limit, cpu.left())) for q in todo}
        spent = []
        for q, att in running.items():
            res, _, sec = att.finish()
            spent.append(sec)
            if res is not None:
                out[q], achieved[q] = res, r
                info["convex_rounded"] += len(convex[q])
        cpu.charge(spent)
    for q in convex:
        if q not in achieved:
            info["skipped"].append(
                {"part": q + 1, "edges": len(convex[q]), "reason": "convex mates could not be rounded"}
            )
    # stage 2: concave edges whose mates were rounded, found again on the (possibly) modified parts
    concave: dict[int, list[tuple[dict, float]]] = {}
    for pr in pairs:
        (p, e), (q, _) = pr["concave"], pr["convex"]
        if q in achieved:
            concave.setdefault(p, []).append((by_edge[(p, e)], achieved[q] + clearance))
    jobs = {}
    for p, wanted in concave.items():
        if cpu.left() <= 0:
            info["skipped"].append({"part": p + 1, "reason": "CPU budget spent"})
            continue
        now = line_edges(out[p], [True] * len(out[p].faces()))
        ids, radii = [], []
        for e, r in wanted:
            hit = next((f for f in now if f["angle_deg"] > 180.0 + 1e-6 and _mates(e, f, 10 * tol)), None)
            if hit is not None and hit["edge"] not in ids:
                ids.append(hit["edge"])
                radii.append(r)
        if ids:
            # the concave rounds run side by side with what is left (at least a second: they are the point)
            jobs[p] = (ids, Attempt(out[p], ids, radii, min(time_limit, max(cpu.left(), 1.0)), adds_material=True))
    for p, (ids, att) in jobs.items():
        res, st, _ = att.finish()
        if res is not None:
            out[p] = res
            info["concave_rounded"] += len(ids)
        else:
            info["skipped"].append({"part": p + 1, "edges": len(ids), "reason": f"concave rounds: {st}"})
    return out, info
