"""Fillets on realized parts, each attempt in a forked child with a time limit.

Edges rounded: where a cut (interface) face meets the shape's outer surface.  Rounding those
only removes material at the outside, so no new collision can appear and the contact faces stay
planar.  A failing OCCT fillet can take ~30 s (docs/design.md section 8, "Fillets"), which is why each attempt
runs in a forked child process that is killed at the limit.  Order: all edges at r (all parts at
once), all at r/2 where OCCT failed, then edge by edge at r/2 while the stage's time budget lasts;
edges that fail every try (or get no time) are reported as skipped.  After a fillet the part
must still be one valid solid that lost less than `max_loss` of its volume.  Lengths in mm.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import tempfile
import time

import build123d as bd
import numpy as np
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
from OCP.TopoDS import TopoDS

from core.geometry.mass import volume
from core.realize.tiling import one_solid
from core.geometry.topology import two_face_edges


def outer_cut_edges(part: bd.Shape, is_cut: list[bool]) -> list[int]:
    """Indices into part.edges() of edges between one cut face and one surface face."""
    return [k for k, _, a, b in two_face_edges(part) if is_cut[a] != is_cut[b]]


def _fillet(part: bd.Shape, edge_ids: list[int], radius) -> bd.Shape:
    """radius: one value for all edges, or one per edge."""
    mk = BRepFilletAPI_MakeFillet(part.wrapped)
    edges = part.edges()
    radii = list(radius) if np.ndim(radius) else [radius] * len(edge_ids)
    for k, r in zip(edge_ids, radii):
        mk.Add(float(r), TopoDS.Edge_s(edges[k].wrapped))
    mk.Build()
    if not mk.IsDone():
        raise RuntimeError("fillet not done")
    return bd.Compound(mk.Shape())


def _child(part: bd.Shape, edge_ids: list[int], radius: float, path: str, conn) -> None:
    try:
        res = _fillet(part, edge_ids, radius)
        bd.export_brep(res, path)
        conn.send(("ok", path))
    except Exception as exc:  # reported to the parent as a failed attempt
        conn.send(("fail", repr(exc)))
    finally:
        conn.close()


class _Attempt:
    """A fillet running in a forked child; poll it, collect it, or kill it."""

    def __init__(self, part: bd.Shape, edge_ids: list[int], radius, adds_material: bool = False):
        ctx = mp.get_context("fork")
        self.adds_material = adds_material  # concave rounds grow the part, convex ones shrink it
        self.part, self.edge_ids, self.radius = part, list(edge_ids), radius
        self.conn, child = ctx.Pipe(duplex=False)
        fd, self.path = tempfile.mkstemp(suffix=".brep")
        os.close(fd)
        self.proc = ctx.Process(target=_child, args=(part, self.edge_ids, radius, self.path, child))
        self.t0 = time.perf_counter()
        self.proc.start()
        child.close()

    def finish(self, wait: float, max_loss: float = 0.05) -> tuple[bd.Shape | None, str, float]:
        status, payload = "timeout", None
        if self.conn.poll(max(wait, 0.0)):
            status, payload = self.conn.recv()
        self.proc.join(0.5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()
        seconds = time.perf_counter() - self.t0
        try:
            if status != "ok":
                return None, status if status == "timeout" else "occt failed", seconds
            res = bd.import_brep(self.path)
        finally:
            os.unlink(self.path)
        solids = res.solids()
        if len(solids) != 1 or not one_solid(solids[0]):
            return None, "result not one valid solid", seconds
        before = volume(self.part)
        loss = (before - volume(solids[0])) / before
        if self.adds_material:
            loss = -loss
        if not (0.0 <= loss <= max_loss):
            return None, f"volume changed by {-loss:.3%}", seconds
        return solids[0], "ok", seconds


def try_fillet(
    part: bd.Shape, edge_ids: list[int], radius: float, time_limit: float, max_loss: float = 0.05
) -> tuple[bd.Shape | None, str]:
    """One attempt in a forked child; returns (result or None, status)."""
    res, st, _ = _Attempt(part, edge_ids, radius).finish(time_limit, max_loss)
    return res, st


def fillet_part(
    part: bd.Shape, edge_ids: list[int], radius: float, time_limit: float, budget: float
) -> tuple[bd.Shape, dict]:
    """Round as many of edge_ids as possible within `budget` seconds (see fillet_parts)."""
    out, info = fillet_parts([part], [edge_ids], radius, time_limit, budget)
    return out[0], info[0]


def fillet_parts(
    parts: list[bd.Shape], edge_lists: list[list[int]], radius: float, time_limit: float, budget: float
) -> tuple[list[bd.Shape], list[dict]]:
    """Fillet every part: all edges at r for all parts at once (children run in parallel), then
    r/2 where OCCT failed (a timeout means slow, not impossible, so r/2 is not retried then), then
    edge by edge at r/2 while the budget (s, for the whole stage) lasts."""
    t_start = time.perf_counter()

    def left() -> float:
        return budget - (time.perf_counter() - t_start)

    out = list(parts)
    infos = [{"candidates": len(e), "radius": None, "filleted": 0, "skipped": [], "attempts": []} for e in edge_lists]
    todo = [k for k, e in enumerate(edge_lists) if e]
    for r in (radius, radius / 2):
        if not todo:
            break
        running = {k: _Attempt(parts[k], edge_lists[k], r) for k in todo}
        deadline = time.perf_counter() + min(time_limit, max(left(), 0.0))
        retry = []
        for k, att in running.items():
            res, st, sec = att.finish(deadline - time.perf_counter())
            infos[k]["attempts"].append({"radius": r, "edges": len(edge_lists[k]), "status": st, "seconds": sec})
            if res is not None:
                out[k] = res
                infos[k].update(radius=r, filleted=len(edge_lists[k]))
            elif st != "timeout":
                retry.append(k)
            else:
                infos[k]["timed_out"] = True
        todo = retry
    # edge by edge at r/2 for parts whose whole-set attempts failed
    r = radius / 2
    for k, info in enumerate(infos):
        if info["filleted"] or not edge_lists[k]:
            continue
        done: list[int] = []
        for e in edge_lists[k]:
            if left() <= 0:
                info["skipped"].append({"edge": e, "reason": "time budget spent"})
                continue
            res, st = try_fillet(parts[k], done + [e], r, min(time_limit, left()))
            if res is None:
                info["skipped"].append({"edge": e, "reason": st})
            else:
                done.append(e)
                out[k] = res
        info.update(radius=r if done else None, filleted=len(done))
    return out, infos
