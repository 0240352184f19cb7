"""The realization's steps that shape the parts after the split (docs/design.md section 4.4):
islands merged into their neighbours, the clearance cut, the rounds (fillets and milling rounds).

Lengths in mm, volumes in mm^3, times in seconds.
"""

from __future__ import annotations

import time

import build123d as bd
import numpy as np

from core.geometry.tessellation import ROUNDED_ANGLE, MeshingError, PartMesh, mesh_deflection, part_meshes, to_manifold
from core.realize.booleans import common, fuse
from core.realize.clearance_split import ClearanceAhead, clearance_split
from core.realize.context import RealizationError, RealizeContext
from core.realize.fabrication import face_sample, plane_key_faces
from core.realize.fillet import fillet_parts_meshed, outer_cut_edges
from core.realize.gaps import mate, mating_gaps, planes_of
from core.realize.island_contacts import IslandContacts
from core.realize.milling import mill
from core.realize.tiling import mesh_overlaps, tiling_check
from core.side_process import SideTask


def merge_islands(ctx: RealizeContext) -> None:
    """Stage islands: every non-largest solid of a part is fused into the part it touches most.
    Sets ctx.nominal_parts (one solid per part), ctx.merges and checks["islands"]."""
    t0 = time.perf_counter()

    def size(s: bd.Solid) -> float:
        return ctx.measured[hash(s)]["volume"] if hash(s) in ctx.measured else s.volume

    solids = [sorted(c.solids(), key=lambda s: -size(s)) for c in ctx.nominal]
    merges = []
    contacts = IslandContacts(10 * ctx.tol)
    for i in range(len(solids)):
        while len(solids[i]) > 1:
            island = solids[i].pop()
            q, area = _neighbour_of_island(island, solids, i, contacts, ctx.cut_flags(island, ctx.nominal_planes))
            if q < 0:
                raise RealizationError(f"part {i + 1} has a piece touching no other part (the shape is not connected)")
            merged, _ = fuse(solids[q][0], [island])
            if len(merged.solids()) != 1:
                raise RealizationError(f"merging an island of part {i + 1} into part {q + 1} did not give one solid")
            merges.append(
                {
                    "from_part": i + 1,
                    "to_part": q + 1,
                    "volume": island.volume,
                    "contact_area": area,
                    "point": list(tuple(island.center())),
                    "island": island,
                    "target": solids[q][0],
                }
            )
            solids[q][0] = merged.solids()[0]
    ctx.merges = merges
    ctx.nominal_parts = [s[0] for s in solids]
    ctx.checks["islands"] = {
        "ran": True,
        "merged": [{k: v for k, v in m.items() if k not in ("island", "target")} for m in merges],
    }
    ctx.timings["islands"] = time.perf_counter() - t0


def _neighbour_of_island(
    island: bd.Solid, parts: list[list[bd.Solid]], owner: int, contacts: IslandContacts, is_cut: list[bool]
) -> tuple[int, float]:
    """The part (index) an island shares the most cut-face area with (mm^2); -1 when it touches none."""
    best, best_a = -1, 0.0
    for q, a in enumerate(contacts.areas(island, is_cut, parts, owner)):
        if q != owner and a > best_a:
            best, best_a = q, a
    return best, best_a


def apply_clearance(ctx: RealizeContext, ahead: ClearanceAhead | None = None) -> None:
    """Stage clearance: the primitives rebuilt with every mating plane moved back by clearance / 2 and
    the shape split again (by ahead's child when it split this model, design.md 17.25), the islands
    merged as in the nominal parts (bridged across the gap), the gaps measured.  Sets ctx.parts,
    ctx.planes, ctx.meshes and checks["clearance"]; with clearance 0 the final parts are the nominal ones."""
    ctx.parts, ctx.planes, ctx.meshes = list(ctx.nominal_parts), ctx.nominal_planes, ctx.nominal_meshes
    clearance = ctx.opts.clearance
    if clearance <= 0:
        return
    t0 = time.perf_counter()
    tol = ctx.tol
    made = ahead.pieces_for(ctx) if ahead is not None else None
    if made is None:
        lo, hi = ctx.lo - ctx.pad, ctx.hi + ctx.pad
        made = clearance_split(ctx.shape, ctx.model, ctx.part, lo, hi, clearance, ctx.diag, ctx.opts.tooth_corner)
    pieces, ctx.planes, c_attempts, checked = made
    csolids = [sorted(c.solids(), key=lambda s: -s.volume) for c in pieces]
    # the same merges as the nominal parts: find each island's shrunk copy by overlap, not by size
    # (equal-sized pieces may sort differently), then join it across the gap with bridge slabs
    for m in ctx.merges:
        i, q = m["from_part"] - 1, m["to_part"] - 1
        overlap = [sum(x.volume for x in common(c, m["island"])[0].solids()) for c in csolids[i]]
        if not overlap or max(overlap) <= 0:
            raise RealizationError(f"the island of part {i + 1} vanished when the clearance was cut")
        c_island = csolids[i].pop(int(np.argmax(overlap)))
        target = next(c for c in csolids[q] if common(c, ctx.nominal_parts[q])[0].solids())
        bridge = _bridge(m["island"], m["target"], clearance, tol, ctx.shape)
        merged, _ = fuse(target, [c_island] + bridge)
        if len(merged.solids()) != 1:
            raise RealizationError(f"with clearance, the island of part {i + 1} could not be joined to part {q + 1}")
        csolids[q] = [merged.solids()[0]] + [c for c in csolids[q] if c is not target]
    if any(len(s) != 1 for s in csolids):
        raise RealizationError(
            f"with clearance {clearance} mm some part is not one solid: "
            f"{[len(s) for s in csolids]}; use a smaller clearance"
        )
    ctx.parts = [s[0] for s in csolids]
    ctx.meshes = part_meshes(ctx.parts)
    # BRepExtrema only (no boolean, no parallel mesh): safe in a child forked here (docs/design.md 17.7)
    ctx.gap_task = SideTask(_mating_gaps, ctx.nominal_parts, ctx.parts, ctx.part.pairs, clearance, ctx.tol)
    tiling = tiling_check(ctx.parts, ctx.shape_vol, expect_full=False, meshes=ctx.meshes, measured=checked)
    ctx.checks["clearance"] = {
        "clearance": clearance,
        "split_attempts": c_attempts,
        "tiling": {k: v for k, v in tiling.items() if k != "parts"},
    }
    if not ctx.checks["clearance"]["tiling"]["ok"]:
        raise RealizationError(f"with clearance the parts are unsound: {ctx.checks['clearance']['tiling']}")
    ctx.timings["clearance"] = time.perf_counter() - t0


def record_gaps(ctx: RealizeContext) -> None:
    """The measured gaps of apply_clearance's side task, joined into checks["clearance"] once the
    parts stand (a realization rebuilt by the thin rule never waits for them)."""
    if ctx.gap_task is None:
        return
    t0 = time.perf_counter()
    gaps, ctx.gap_task = ctx.gap_task.result(), None
    vals = [v for g in gaps.values() for v in (g["min"], g["max"]) if v is not None]
    rec = ctx.checks["clearance"]
    ctx.checks["clearance"] = {
        "clearance": rec["clearance"],
        "split_attempts": rec["split_attempts"],
        "mating_pairs": gaps,
        "min_gap": min(vals, default=None),
        "max_gap": max(vals, default=None),
        "tiling": rec["tiling"],
    }
    ctx.timings["clearance"] += time.perf_counter() - t0


def drop_gaps(ctx: RealizeContext) -> None:
    """Stop the gap measure of a realization that will not stand (failed or rebuilt)."""
    if ctx.gap_task is not None:
        ctx.gap_task.cancel()
        ctx.gap_task = None


def _mating_gaps(
    nominal: list[bd.Solid], parts: list[bd.Solid], pairs: list[tuple[int, int]], clearance: float, tol: float
) -> dict[str, dict]:
    """Per neighbouring pair that mates in the nominal parts: its mating faces' count and smallest and
    largest gap (mm) between the clearance parts."""
    gaps = {}
    pl_nom = [planes_of(p) for p in nominal]
    pl_cl = [planes_of(p) for p in parts]
    for a, b in pairs:
        if mate(nominal[a], nominal[b], 0.0, 10 * tol, pl_nom[a], pl_nom[b]):
            g = mating_gaps(parts[a], parts[b], clearance, 10 * tol, pl_cl[a], pl_cl[b])
            gaps[f"{a + 1}-{b + 1}"] = {"faces": len(g), "min": min(g, default=None), "max": max(g, default=None)}
    return gaps


def _bridge(island: bd.Solid, target: bd.Solid, clearance: float, tol: float, shape: bd.Solid) -> list[bd.Shape]:
    """Slabs that fill the clearance gap where an island touches the part it was merged into."""
    shell = bd.Compound(target.faces())
    out = []
    for f in island.faces():
        s = face_sample(f)
        if s is None or shell.distance_to(bd.Vector(*s[0])) > 10 * tol:
            continue
        n = np.array(tuple(f.normal_at()))
        slab = bd.Solid.extrude(f.moved(bd.Location(tuple(-0.5 * clearance * n))), tuple(clearance * n))
        out.extend(common(shape, slab)[0].solids())
    return out


def _round_meshes(
    parts: list[bd.Solid], made: dict[int, tuple], deflection: float
) -> tuple[list[PartMesh] | None, dict[int, dict]]:
    """Every rounded part's mesh at `deflection` (mm) and the self-crossing screens made with them:
    the fillet children's where they made one, the others made here; (None, {}) when one part's
    tessellation is not watertight (the exact self-interference test then runs on every part)."""
    meshes, screens = [], {}
    for i, p in enumerate(parts):
        if i in made:
            mesh, screens[i] = made[i]
        else:
            try:
                mesh = to_manifold(p, deflection, interior_angle=ROUNDED_ANGLE)
            except MeshingError:
                mesh = None
        if mesh is None:
            return None, {}
        meshes.append(mesh)
    return meshes, screens


def apply_rounds(ctx: RealizeContext) -> None:
    """Stage rounds: outer cut edges filleted (radius opts.fillet) and, for a milling tool
    (opts.mill_radius), concave edges between cut faces rounded.  Replaces ctx.parts; fills
    checks["fillet"] and checks["milling"] when they ran."""
    opts, tol = ctx.opts, ctx.tol
    if opts.fillet > 0:
        t0 = time.perf_counter()
        edge_lists = [outer_cut_edges(p, plane_key_faces(p, ctx.planes, 10 * tol)) for p in ctx.parts]
        # the rounded parts' meshes are made in the fillet children, at the deflection of the parts
        # before rounding (docs/design.md 17.8); not when milling rounds change the parts after
        deflection = mesh_deflection(ctx.parts) if opts.mill_radius <= 0 else None
        beside, nominal = opts.beside_rounds, ctx.nominal_parts
        filleted, reps, made = fillet_parts_meshed(
            ctx.parts,
            edge_lists,
            opts.fillet,
            opts.fillet_time_limit,
            opts.fillet_budget,
            deflection,
            beside=None if beside is None else lambda: beside(nominal),
        )
        if deflection is not None:
            ctx.meshes, ctx.round_screens = _round_meshes(filleted, made, deflection)
        info = []
        for i, (p, rep) in enumerate(zip(ctx.parts, reps)):
            all_edges = p.edges()
            for s in rep["skipped"]:
                s["point"] = list(tuple(all_edges[s["edge"]].center()))
            info.append({"part": i + 1, **rep})
        ctx.parts = filleted
        ctx.checks["fillet"] = {
            "radius": opts.fillet,
            "per_part": info,
            "filleted_edges": sum(r["filleted"] for r in info),
            "skipped_edges": sum(len(r["skipped"]) for r in info),
        }
        ctx.timings["fillet"] = time.perf_counter() - t0
    if opts.mill_radius > 0:
        t0 = time.perf_counter()
        flags = [plane_key_faces(p, ctx.planes, 10 * tol) for p in ctx.parts]
        ctx.parts, minfo = mill(
            ctx.parts, flags, opts.mill_radius, opts.clearance, tol, opts.fillet_time_limit, opts.fillet_budget
        )
        minfo["overlap_after"] = max(mesh_overlaps(ctx.parts).values(), default=0.0)
        ctx.checks["milling"] = minfo
        ctx.timings["milling"] = time.perf_counter() - t0
        if minfo["overlap_after"] > 1e-6 * ctx.shape_vol:
            raise RealizationError(f"milling rounds made parts overlap by {minfo['overlap_after']:.4g} mm^3")
