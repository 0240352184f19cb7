"""The realization's checks (docs/design.md section 4.4): the nominal parts tile the shape, the
finite motion is free of collisions, the final parts do not intersect themselves, and the thin-material
rule holds on them (with tooth repairs and a rebuild when it does not).

Lengths in mm, volumes in mm^3, times in seconds.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING, Callable

import build123d as bd

from core.fabrication.thickness import thin_material
from core.geometry.tessellation import PartMesh, part_meshes
from core.model.interface import InterfaceModel
from core.realize.context import RealizationError, RealizeContext, RealizeOptions, tooth_near
from core.realize.motion_check import finite_motion, path_uniqueness
from core.realize.thin_repair import repair_thin, unlocks
from core.realize.tooth_widening import widen_thin_teeth
from core.realize.tiling import mesh_self_crossings, self_interference, tiling_check

if TYPE_CHECKING:
    from core.realize.realization import Realization


def check_tiling(ctx: RealizeContext) -> None:
    """The nominal parts tile the shape (no gap, no overlap); sets ctx.nominal_meshes and
    checks["tiling"], RealizationError when they do not."""
    t0 = time.perf_counter()
    ctx.nominal_meshes = part_meshes(ctx.nominal_parts)
    ctx.checks["tiling"] = tiling = tiling_check(
        ctx.nominal_parts, ctx.shape_vol, expect_full=True, meshes=ctx.nominal_meshes, measured=ctx.measured
    )
    if not tiling["ok"]:
        raise RealizationError(
            f"the nominal parts do not tile the shape: { {k: v for k, v in tiling.items() if k != 'parts'} }"
        )
    ctx.timings["tiling"] = time.perf_counter() - t0


def check_finite_motion(ctx: RealizeContext) -> None:
    """The finite disassembly path sampled for collisions, on the parts before rounds: rounding outer
    edges only removes material, so it cannot add a collision, and the rounds would multiply the mesh
    size.  With opts.path_check, also that the motion stays the only one early on the path."""
    opts = ctx.opts
    if not opts.motion_check:
        return
    t0 = time.perf_counter()
    ctx.checks["finite_motion"] = motion = finite_motion(ctx.parts, ctx.model.directions, meshes=ctx.meshes)
    motion["on"] = "parts before fillets" + (" (with clearance)" if opts.clearance > 0 else "")
    ctx.timings["finite_motion"] = time.perf_counter() - t0
    if opts.path_check:
        # on the nominal parts, where the sliding walls touch; before the first pair comes free
        t0 = time.perf_counter()
        s1 = motion["first_pair_free_at_s"]
        steps = path_uniqueness(ctx.nominal_parts, ctx.model.directions, [0.05 * s1, 0.5 * s1])
        ctx.checks["path_uniqueness"] = {"ok": all(x["unique"] for x in steps), "samples": steps}
        ctx.timings["path_uniqueness"] = time.perf_counter() - t0


def check_self_intersection(ctx: RealizeContext) -> None:
    """The final geometry (after clearance and rounds) is free of self-intersections.  BOPAlgo's test
    costs about a second per torus part and seconds on mesh-made parts, so a tessellation screen runs
    first and the exact test only where triangles of new faces cross (or when opts.self_check).
    Rounded parts: their meshes and screens come from the rounds stage (the fillet children,
    docs/design.md 17.8) when it made them, else they are re-tessellated into ctx.meshes here (None
    when one is not watertight)."""
    t0 = time.perf_counter()
    opts, planes = ctx.opts, ctx.planes
    rounded = opts.fillet > 0 or opts.mill_radius > 0
    if rounded and ctx.round_screens is None:
        ctx.meshes = _meshes_or_none(ctx.parts)
    modified = rounded or opts.tooth_corner > 0  # curved faces the plane flags do not know
    reports, screens = {}, {}
    for i, p in enumerate(ctx.parts):
        if ctx.meshes is not None and not opts.self_check:
            flags = None if modified else ctx.cut_flags(p, planes)
            made = (ctx.round_screens or {}).get(i)
            screens[i] = made if made is not None else mesh_self_crossings(ctx.meshes[i], flags)
            if screens[i]["crossing_pairs"] == 0:
                continue
        # OCCT also flags adjacent faces that only touch on their shared edge and crossings the input
        # already had (a mesh accepted with allow_self_intersection); only new, real ones count
        reports[i] = self_interference(p, ctx.shape, 10 * ctx.tol, cut_planes=None if modified else planes)
    bad = [i + 1 for i, r in reports.items() if not r["ok"]]
    ctx.checks["self_intersection"] = {
        "ran": True,
        "method": "tessellation screen (crossing triangles), then BRepAlgoAPI_Check "
        "(self-interference, reports classified) on the parts it flags",
        "screened": {str(i + 1): sc for i, sc in screens.items()},
        "parts_checked_exactly": [i + 1 for i in reports],
        "bad_parts": bad,
        "per_part": {
            str(i + 1): {k: v for k, v in r.items() if k != "ok"}
            for i, r in reports.items()
            if r["real"] or r["inherited"] or r["touching"]
        },
    }
    ctx.timings["self_intersection"] = time.perf_counter() - t0
    if bad:
        raise RealizationError(f"part(s) {bad} intersect themselves after clearance/fillets")


def _meshes_or_none(parts: list[bd.Solid]) -> list[PartMesh] | None:
    """Tessellations of filleted or milled parts, or None when one is not watertight (the exact
    self-interference test then runs on every part)."""
    try:
        return part_meshes(parts)
    except RuntimeError:
        return None


def rebuild_options(ctx: RealizeContext) -> RealizeOptions:
    """The options of a realization rebuilt after a thin-rule repair: the same tau, one repair round
    fewer, the input already checked, no second prediction (design.md 17.12)."""
    return replace(
        ctx.opts,
        min_thickness=ctx.tau,
        allow_thin=False,
        thin_repairs=ctx.thin_repairs - 1,
        input_checked=True,
        predict_thin=False,
    )


def check_thickness(
    ctx: RealizeContext, rebuild: Callable[[InterfaceModel, RealizeOptions], Realization]
) -> Realization | None:
    """The thin-material rule on the final parts.  When it fails, the teeth beside the thin spots are
    pulled back or dropped and the repaired model realized again by rebuild(model, options) (one
    repair round fewer); that result is returned.  None when the parts stand (within the rule, or
    allow_thin); RealizationError otherwise."""
    t0 = time.perf_counter()
    opts, tau, model = ctx.opts, ctx.tau, ctx.model
    thin = thin_material(ctx.parts, ctx.shape, tau, meshes=ctx.meshes)
    record = ctx.checks["thickness"] = {"ran": True, "on": "final parts", **thin.to_dict(), "repairs": []}
    ctx.timings["thickness"] = time.perf_counter() - t0
    if thin.ok:
        return None
    fix = repair_thin(model, thin, lambda p: tooth_near(model, p, 2 * tau)) if ctx.thin_repairs > 0 else None
    lost = unlocks(ctx.shape, *fix) if fix is not None else None
    if (fix is None or lost is not None) and ctx.thin_repairs > 0:
        # pulling back or dropping teeth does not help: widen the teeth the clearance left thinner than tau
        wide = widen_thin_teeth(model, ctx.part, tau, opts.clearance, ctx.slab_margin)
        if wide is not None:
            fix, lost = wide, None
    if lost is not None:  # not rebuilt: its parts could not pass the verification
        record["repair_failed"] = f"the repair drops a tooth the lock needs ({lost})"
    if fix is not None and lost is None:
        try:
            again = rebuild(fix[0], rebuild_options(ctx))
            again.checks["thickness"]["repairs"][:0] = [{"round_excess": thin.worst.excess, "changes": fix[1]}]
            return again
        except RealizationError as exc:
            # a repair that does not reach the rule only costs teeth (and often the lock):
            # with allow_thin the unrepaired parts are kept
            record["repair_failed"] = str(exc)
    if not opts.allow_thin:
        raise RealizationError(
            f"thin material: {thin.describe(limit=1)}; "
            + (
                "dropping the teeth beside it would unlock the motion"
                if lost is not None
                else "the teeth beside it could not be repaired"
                if fix is not None
                else "too little of it lies beside teeth to repair (cone faces made it)"
            )
        )
    return None
