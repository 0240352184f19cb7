"""Fillets on realized parts, each attempt in a forked child under a CPU-time limit (core.realize.attempts).

Edges rounded: where a cut (interface) face meets the shape's outer surface.  Rounding those
only removes material at the outside, so no new collision can appear and the contact faces stay
planar.  Order: all edges at r (all parts at once; r/2 on edges without room for r,
core.realize.round_room), all at r/2 where OCCT failed (as soon as that part's attempt at r has
failed, when the budget allows it), then edge by edge at r/2 while the stage's CPU budget lasts;
edges that fail every try (or get no budget) are reported as skipped.  After a fillet the part must still be one valid solid that lost less than `max_loss` of
its volume.  Limits are CPU seconds, so the rounded parts do not depend on the machine's load.
Lengths in mm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from multiprocessing.connection import wait

import build123d as bd

from core.geometry.topology import two_face_edges
from core.realize.attempts import CPU_LIMIT_STATUS, STALL_SECONDS, Attempt, CpuBudget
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


def _whole_sets(
    parts, edge_lists, radius, time_limit, budget: CpuBudget, out, infos, meshes, deflection, beside: Beside
) -> None:
    """All of a part's edges in one attempt, all parts side by side: at r (r/2 on the edges without
    room for r), then at r/2 where OCCT failed (an attempt stopped at its CPU limit is slow, not
    impossible, so r/2 is not retried then).  An accepted result is final: with a deflection its
    child's mesh and screen go to meshes[k].  Each round is charged to the budget as one.  beside:
    run once as soon as at most one child computes (a core idle)."""
    todo = [k for k, e in enumerate(edge_lists) if e]
    if not todo or budget.left() <= 0:
        return

    def start(k: int, plan: tuple, limit: float, rnd: int) -> tuple:
        return Attempt(parts[k], edge_lists[k], plan[0], limit, mesh_deflection=deflection), plan, rnd

    limit = min(time_limit, budget.left())
    plans: dict[int, tuple] = {}
    running: dict[int, tuple] = {}
    # each part's child starts once its own radii are known, beside the next part's (17.19); the part with
    # the most edges first: its attempt is the longest, and a failure's r/2 retry must not start last (17.25)
    for k in sorted(todo, key=lambda j: -len(edge_lists[j])):
        plans[k] = _first_radii(parts[k], edge_lists[k], radius)
        running[k] = start(k, plans[k], limit, 0)
    halves = {k: ([radius / 2] * len(edge_lists[k]), []) for k in todo if any(r > radius / 2 for r in plans[k][0])}
    # the r/2 round's limit is min(time_limit, the budget left after the r round), in whole CPU seconds
    # (Attempt); the r round is charged less than its largest limit + 1 (SIGKILL there), so when this
    # holds the r/2 children get ceil(time_limit) whatever the r round spends, and a part that fails at
    # r goes on at r/2 at once instead of waiting for the others (design.md 17.13)
    at_once = budget.left() - max(att.cpu_limit for att, _, _ in running.values()) >= math.ceil(time_limit)
    spent: list[list[float]] = [[], []]
    later: list[int] = []
    while running:
        if len(running) <= 1:
            beside.run()
        k = _done_first(running)
        att, plan, rnd = running.pop(k)
        res, st, sec = att.finish()
        spent[rnd].append(sec)
        _record(infos[k], len(edge_lists[k]), plan, st, sec)
        if res is not None:
            out[k], meshes[k] = res, (att.mesh, att.screen)
        elif rnd == 0 and st != CPU_LIMIT_STATUS and k in halves:
            if at_once:
                running[k] = start(k, halves[k], time_limit, 1)
            else:
                later.append(k)
        if not running and later:  # the r/2 round after the r round, its limit from what is left
            budget.charge(spent[0])
            spent[0] = []
            if budget.left() > 0:
                running = {j: start(j, halves[j], min(time_limit, budget.left()), 1) for j in later}
            later = []
    budget.charge(spent[0])
    budget.charge(spent[1])


class Beside:
    """The caller's work for a core the fillet children leave idle (design.md 17.19), run at most once."""

    def __init__(self, work: Callable[[], None] | None):
        self.work = work

    def run(self) -> None:
        work, self.work = self.work, None
        if work is not None:
            work()


def _done_first(running: dict[int, tuple]) -> int:
    """A part whose child has sent its result or ended, the lowest first; when none has for STALL_SECONDS,
    the lowest part (its finish() waits for it, and stops it when it makes no CPU progress)."""
    keys = sorted(running)
    until = time.monotonic() + STALL_SECONDS
    while time.monotonic() < until:
        for k in keys:
            att = running[k][0]
            if att.conn.poll(0) or not att.proc.is_alive():
                return k
        wait([running[k][0].conn for k in keys] + [running[k][0].proc.sentinel for k in keys], timeout=1.0)
    return keys[0]


def _record(info: dict, n_edges: int, plan: tuple, status: str, seconds: float) -> None:
    """One whole-set attempt in the part's record; an accepted one sets the part's radius."""
    r, half = max(plan[0]), plan[1]
    at_half = {"half_radius_edges": half} if half else {}
    info["attempts"].append({"radius": r, "edges": n_edges, **at_half, "status": status, "seconds": seconds})
    if status == "ok":
        info.update(radius=r, filleted=n_edges, **at_half)
    elif status == CPU_LIMIT_STATUS:
        info["cpu_limit"] = True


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
    beside: Callable[[], None] | None = None,
) -> tuple[list[bd.Shape], list[dict], dict[int, tuple]]:
    """Fillet every part: whole edge sets first (_whole_sets), then edge by edge at r/2 for the parts
    where those failed, while the budget lasts.  time_limit: CPU seconds per attempt; budget: CPU
    seconds for the whole stage (a round of side-by-side attempts costs its largest one).
    deflection (mm): the parts rounded by a whole-set attempt come with their mesh at it and its
    self-crossing screen, made in the attempt's child: {part index: (PartMesh or None, screen)}.
    beside: the caller's work, run once when at most one attempt computes (in the whole sets' last
    attempts, else after them: edge by edge is one attempt at a time)."""
    cpu = CpuBudget(budget)
    out = list(parts)
    infos = [{"candidates": len(e), "radius": None, "filleted": 0, "skipped": [], "attempts": []} for e in edge_lists]
    meshes: dict[int, tuple] = {}
    idle = Beside(beside)
    _whole_sets(parts, edge_lists, radius, time_limit, cpu, out, infos, meshes, deflection, idle)
    idle.run()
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
