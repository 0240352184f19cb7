"""Fillets on realized parts, each attempt in a forked child under a CPU-time limit (core.realize.attempts).

Edges rounded: where a cut (interface) face meets the shape's outer surface.  Rounding those
only removes material at the outside, so no new collision can appear and the contact faces stay
planar.  Order: all edges at r (all parts at once; r/2 on edges without room for r,
core.realize.round_room), all at r/2 where OCCT failed, then edge by edge
at r/2 while the stage's CPU budget lasts; edges that fail every try (or get no budget) are reported
as skipped.  After a fillet the part must still be one valid solid that lost less than `max_loss` of
its volume.  Limits are CPU seconds, so the rounded parts do not depend on the machine's load.
Lengths in mm.
"""

from __future__ import annotations

import build123d as bd

from core.geometry.topology import two_face_edges
from core.realize.attempts import CPU_LIMIT_STATUS, Attempt, CpuBudget
from core.realize.round_room import round_radii


def outer_cut_edges(part: bd.Shape, is_cut: list[bool]) -> list[int]:
    """Indices into part.edges() of edges between one cut face and one surface face."""
    return [k for k, _, a, b in two_face_edges(part) if is_cut[a] != is_cut[b]]


def fillet_part(
    part: bd.Shape, edge_ids: list[int], radius: float, time_limit: float, budget: float
) -> tuple[bd.Shape, dict]:
    """Round as many of edge_ids as possible within `budget` CPU seconds (see fillet_parts)."""
    out, info = fillet_parts([part], [edge_ids], radius, time_limit, budget)
    return out[0], info[0]


def _first_radii(part: bd.Shape, edge_ids: list[int], radius: float) -> tuple[list[float], list[int]]:
    """The first attempt's radius per edge (round_radii: r/2 where a round of r has no room) and the
    edges given r/2."""
    radii = round_radii(part, edge_ids, radius)
    return radii, [e for e, r in zip(edge_ids, radii) if r < radius]


def _whole_sets(parts, edge_lists, radius, time_limit, budget: CpuBudget, out, infos, meshes, deflection) -> None:
    """All of a part's edges in one attempt, all parts side by side: at r (r/2 on the edges without
    room for r), then at r/2 where OCCT failed (an attempt stopped at its CPU limit is slow, not
    impossible, so r/2 is not retried then).  An accepted result is final: with a deflection its
    child's mesh and screen go to meshes[k]."""
    todo = [k for k, e in enumerate(edge_lists) if e]
    plans = {k: _first_radii(parts[k], edge_lists[k], radius) for k in todo}
    for first in (True, False):
        if not first:  # r/2 everywhere, unless the first attempt already was that
            todo = [k for k in todo if any(r > radius / 2 for r in plans[k][0])]
            plans = {k: ([radius / 2] * len(edge_lists[k]), []) for k in todo}
        if not todo or budget.left() <= 0:
            return
        limit = min(time_limit, budget.left())
        running = {k: Attempt(parts[k], edge_lists[k], plans[k][0], limit, mesh_deflection=deflection) for k in todo}
        retry, spent = [], []
        for k, att in running.items():
            res, st, sec = att.finish()
            spent.append(sec)
            r, half = max(plans[k][0]), plans[k][1]
            at_half = {"half_radius_edges": half} if half else {}
            infos[k]["attempts"].append(
                {"radius": r, "edges": len(edge_lists[k]), **at_half, "status": st, "seconds": sec}
            )
            if res is not None:
                out[k] = res
                meshes[k] = (att.mesh, att.screen)
                infos[k].update(radius=r, filleted=len(edge_lists[k]), **at_half)
            elif st != CPU_LIMIT_STATUS:
                retry.append(k)
            else:
                infos[k]["cpu_limit"] = True
        budget.charge(spent)
        todo = retry


def fillet_parts(
    parts: list[bd.Shape], edge_lists: list[list[int]], radius: float, time_limit: float, budget: float
) -> tuple[list[bd.Shape], list[dict]]:
    """Fillet every part (see fillet_parts_meshed); returns the parts and the per-part records."""
    out, infos, _ = fillet_parts_meshed(parts, edge_lists, radius, time_limit, budget)
    return out, infos


def fillet_parts_meshed(
    parts: list[bd.Shape],
    edge_lists: list[list[int]],
    radius: float,
    time_limit: float,
    budget: float,
    deflection: float | None = None,
) -> tuple[list[bd.Shape], list[dict], dict[int, tuple]]:
    """Fillet every part: whole edge sets first (_whole_sets), then edge by edge at r/2 for the parts
    where those failed, while the budget lasts.  time_limit: CPU seconds per attempt; budget: CPU
    seconds for the whole stage (a round of side-by-side attempts costs its largest one).
    deflection (mm): the parts rounded by a whole-set attempt come with their mesh at it and its
    self-crossing screen, made in the attempt's child: {part index: (PartMesh or None, screen)}."""
    cpu = CpuBudget(budget)
    out = list(parts)
    infos = [{"candidates": len(e), "radius": None, "filleted": 0, "skipped": [], "attempts": []} for e in edge_lists]
    meshes: dict[int, tuple] = {}
    _whole_sets(parts, edge_lists, radius, time_limit, cpu, out, infos, meshes, deflection)
    r = radius / 2
    for k, info in enumerate(infos):
        if info["filleted"] or not edge_lists[k]:
            continue
        done: list[int] = []
        for e in edge_lists[k]:
            if cpu.left() <= 0:
                info["skipped"].append({"edge": e, "reason": "CPU budget spent"})
                continue
            res, st, sec = Attempt(parts[k], done + [e], r, min(time_limit, cpu.left())).finish()
            cpu.charge([sec])
            if res is None:
                info["skipped"].append({"edge": e, "reason": st})
            else:
                done.append(e)
                out[k] = res
        info.update(radius=r if done else None, filleted=len(done))
    return out, infos, meshes if deflection is not None else {}
