"""The thin rule's clearance-driven repair predicted before the first build (docs/design.md 17.12).

With clearance c every mating wall moves back by c/2 (core.realize.primitives), so a skin beside a
tooth or a wedge along a tooth wall that the nominal pre-screen passes can break the thin rule on
the clearance parts.  The final rule then repairs the teeth beside it and the whole realization is
built again: the first build is wasted.  Here the input's tessellation (the one the rule measures
the input on) is cut by the clearance regions G_i^c (core.io.mesh_parts.region_manifolds, the same
primitives as the B-rep split) and the final rule (core.fabrication.thickness.thin_rule, same
sampler, same allowance MAX_EXCESS) is measured on the pieces.

The prediction decides only clear cases: every part's excess must lie more than MARGIN from the
allowance (the sampling noise between this estimate and the B-rep one), and it abstains where the
B-rep's own steps decide what the parts are (islands merged across the gap, rounds that remove the
wedges along outer cut edges).  Lengths in mm, shares are fractions of surface area.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from core.fabrication.thickness import (
    DEFAULT_SAMPLES,
    MAX_EXCESS,
    ThinReport,
    input_thinness,
    on_input_by_triangle,
    thin_rule,
)
from core.io.mesh_parts import _solids, region_manifolds
from core.model.interface import InterfaceModel
from core.realize.check_steps import rebuild_options
from core.realize.context import RealizationError, RealizeContext, RealizeOptions, tooth_near
from core.realize.thin_prescreen import SLIVER_REL, _cut_mask, _source
from core.realize.thin_repair import MIN_SPOT_SHARE, facing_side, repair_thin, unlocks

if TYPE_CHECKING:
    from core.realize.realization import Realization

# how far from the allowance a part's predicted excess must lie: the B-rep parts' meshes measure
# ~0.2 points more thin area than this split, and a 2000-sample share near 2 % has a standard
# error of ~0.35 points, so a part predicted 0.4 points over breaks the B-rep rule ~19 times in 20
MARGIN = 0.004


@dataclass
class ClearancePrediction:
    """The rule predicted on the clearance regions' mesh split (None: no prediction), why, seconds."""

    report: ThinReport | None
    why: str
    seconds: float

    @property
    def clear_failure(self) -> bool:
        """Some part clearly breaks the rule and no part lies within MARGIN of the allowance."""
        if self.report is None:
            return False
        excess = np.array([p.excess for p in self.report.parts])
        return bool(np.all(np.abs(excess - MAX_EXCESS) > MARGIN) and np.any(excess > MAX_EXCESS))

    def to_dict(self) -> dict:
        out: dict = {"ran": self.report is not None, "why": self.why, "seconds": self.seconds}
        if self.report is not None:
            out.update(
                on="input tessellation cut by the clearance regions (manifold3d), before the first build",
                margin=MARGIN,
                clear_failure=self.clear_failure,
                parts=[{"part": p.part, "share": p.share, "excess": p.excess} for p in self.report.parts],
            )
        return out


def predict_clearance_thin(
    shape,
    model: InterfaceModel,
    tau: float,
    clearance: float,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
) -> ClearancePrediction:
    """The thin rule predicted for the clearance parts of `model` on `shape` (a build123d Solid);
    lo..hi: the box the B-rep primitives are cut to (mm), so the cone vertices are the split's own.
    No prediction (report None) when a region's piece is not one solid: the B-rep merges islands
    across the gap with bridges this split does not have."""
    t0 = time.perf_counter()
    if model.steps:
        return ClearancePrediction(None, "separating steps: their clearance regions are the B-rep's", 0.0)
    _, (iv, it, idefl) = input_thinness(shape, tau, samples=samples, seed=seed)
    source, _ = _source(iv, it)
    sid = source.original_id()
    surfaces = []
    try:
        for i, g in enumerate(region_manifolds(model, lo, hi, clearance)):
            comps, _ = _solids(source ^ g, SLIVER_REL * source.volume())
            if len(comps) != 1:
                why = f"part {i + 1} comes out in {len(comps)} solids (islands are merged on the B-rep)"
                return ClearancePrediction(None, why, time.perf_counter() - t0)
            v, t, cut = _cut_mask(comps[0], sid)
            surfaces.append((v, t, on_input_by_triangle(cut)))
    except RuntimeError as exc:  # manifold3d cannot take a piece: the final rule alone judges
        return ClearancePrediction(None, f"the mesh split failed: {exc}", time.perf_counter() - t0)
    report = thin_rule(surfaces, shape, tau, samples=samples, seed=seed, deflection=idefl)
    return ClearancePrediction(report, "measured", time.perf_counter() - t0)


def repair_predicted_thin(
    ctx: RealizeContext, rebuild: Callable[[InterfaceModel, RealizeOptions], Realization]
) -> Realization | None:
    """Stage thin prediction: when the clearance parts will clearly break the thin rule, the teeth
    beside the thin spots are pulled back or dropped now (core.realize.thin_repair, as the final rule
    would) and the repaired model is realized by rebuild(model, options) with one repair round fewer;
    that result is returned.  None when the realization goes on with ctx.model: a rebuilt realization
    (opts.predict_thin off), no clearance, rounds (fillets, milling: they remove the wedges along outer
    cut edges after the clearance; cnc3's rounded tooth corners: the mesh regions' are square), allow_thin, no repair round left, no clear failure, no repair, or
    a repair that fails to realize (then the first build, its final rule and its repair decide)."""
    opts = ctx.opts
    rounded = opts.fillet > 0 or opts.mill_radius > 0 or opts.tooth_corner > 0
    if not opts.predict_thin or opts.clearance <= 0 or rounded or opts.allow_thin or ctx.thin_repairs <= 0:
        return None
    t0 = time.perf_counter()
    model = ctx.model
    pred = predict_clearance_thin(ctx.shape, model, ctx.tau, opts.clearance, ctx.lo - ctx.pad, ctx.hi + ctx.pad)
    ctx.checks["thin_prediction"] = record = pred.to_dict()
    ctx.timings["thin_prediction"] = time.perf_counter() - t0
    if pred.report is None or not pred.clear_failure:
        return None
    if not _one_side_per_tooth(model, pred.report):
        record["repair"] = "none: thin spots on two sides of one tooth (the B-rep's thinnest sample picks the side)"
        return None
    fix = repair_thin(model, pred.report, lambda p: tooth_near(model, p, 2 * ctx.tau))
    lost = unlocks(ctx.shape, *fix) if fix is not None else None
    if fix is None or lost is not None:
        record["repair"] = "none (the final rule decides on the built parts)"
        return None
    try:
        again = rebuild(fix[0], rebuild_options(ctx))
    except RealizationError as exc:
        record["repair_failed"] = str(exc)
        return None
    round_ = {"round_excess": pred.report.worst.excess, "changes": fix[1], "predicted": record}
    again.checks["thickness"]["repairs"][:0] = [round_]
    return again


def _one_side_per_tooth(model: InterfaceModel, report: ThinReport) -> bool:
    """Every tooth beside the thin spots of the parts that break the rule has them on one side (or its
    cap).  The repair pulls back the side facing a tooth's thinnest spot; where a tooth has thin
    spots on two sides, which one the B-rep parts' samples find thinnest is chance."""
    sides: dict[tuple[int, int], set[tuple[str, float]]] = {}
    for part in report.parts:
        if part.excess <= report.max_excess:
            continue
        for spot in part.spots:
            near = tooth_near(model, np.asarray(spot.point), 2 * report.tau) if spot.share >= MIN_SPOT_SHARE else None
            if near is not None:
                pair = model.pairs[near[0]]
                tooth = pair.teeth[near[1]]
                sides.setdefault(near, set()).add(
                    facing_side(tooth, pair.normal, tooth.owner == pair.i, np.asarray(spot.point))
                )
    return all(len(s) == 1 for s in sides.values())
