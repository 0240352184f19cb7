"""cnc3: every tooth wall keeps 2R of planar contact, or the design is refused (docs/design.md section 6.1).

A built cnc3 tooth w wide touches its pocket on its side walls only between the footprint's corner rounds,
over w - 2R + C, and over its depth less C (core.kinematic_design.holding_predict.tooth_section, the one
source of that width).  Issue 10 item 7 wants no tooth narrower than 2R: a 0.5 mm strip is not a joint.
Where the shape leaves no room for teeth 4R - C wide (the 30 mm beam nodes at R 3) no candidate meets it,
and the design is refused before anything is built, naming the tool radius the widest teeth found would
fit.  The holding measure of the final parts is held to the same bound (core.pipeline.try_candidate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.errors import InputError
from core.kinematic_design.holding_predict import tooth_section
from core.model.interface import InterfaceModel
from core.model.shape_probe import ShapeProbe
from core.process.options import Process

SLACK = 1e-6  # relative: a wall exactly 2R wide (joint_l's 11.8 mm teeth: 6 - 5e-13 mm measured) passes
FIT_STEP = 0.1  # mm: the suggested tool radius is rounded down to this


@dataclass(frozen=True)
class NarrowTooth:
    """A tooth whose built walls keep less than 2R of plane (parts 1-based, mm)."""

    pair: tuple[int, int]
    width: float  # the tooth's short side as designed
    section: float  # its narrowest planar wall inside the shape, as built
    fit_radius: float  # the largest tool radius at which this tooth's walls would keep 2R


def narrow_teeth(model: InterfaceModel, probe: ShapeProbe, process: Process) -> list[NarrowTooth]:
    """The teeth of model whose planar walls inside the shape are under 2R once built (cnc3; else none)."""
    if not process.cnc3:
        return []
    need = 2 * process.tool_radius * (1 - SLACK)
    out = []
    for p in model.pairs:
        for t in p.teeth:
            s = tooth_section(probe, p, t, process.tooth_corner, process.clearance)
            if s is not None and s < need:
                w = 2 * min(t.half_u, t.half_v)
                # w - 2R + C >= 2R and depth - C >= 2R
                fit = min((w + process.clearance) / 4, (t.depth - process.clearance) / 2)
                out.append(NarrowTooth((p.i + 1, p.j + 1), w, s, fit))
    return out


def contacts_wide(holding: dict, process: Process) -> bool:
    """Does a built design's holding section (core.fabrication.holding.holding_section) keep every contact
    region at least 2R wide?  (cnc3; always in other processes and without a measured section.)"""
    width = holding.get("min_section_width")
    return not process.cnc3 or width is None or width >= 2 * process.tool_radius * (1 - SLACK)


def wide_models(models: list[InterfaceModel], probe: ShapeProbe, process: Process) -> list[InterfaceModel]:
    """The candidates whose teeth all keep 2R of planar wall (cnc3; every one otherwise), in their order;
    InputError naming the widest contact found and the tool radius that fits when there were some and none
    does."""
    if not process.cnc3 or not models:
        return models
    narrow = [narrow_teeth(m, probe, process) for m in models]
    kept = [m for m, n in zip(models, narrow) if not n]
    if kept:
        return kept
    # the candidate that comes nearest: the largest tool radius at which all its teeth would fit
    best = max(narrow, key=lambda n: min(t.fit_radius for t in n))
    worst = min(best, key=lambda t: t.section)
    fit = math.floor(min(t.fit_radius for t in best) / FIT_STEP + 1e-9) * FIT_STEP
    raise InputError(
        f"--tool-radius {process.tool_radius:g} mm is too large for this shape's teeth: the best cnc3 design found "
        f"keeps {worst.section:.2f} mm of planar contact on a tooth wall (parts {worst.pair[0]}-{worst.pair[1]}, "
        f"a {worst.width:.2f} mm tooth between corner rounds), under 2R = {2 * process.tool_radius:g} mm; "
        f"its teeth keep 2R with --tool-radius {fit:.1f} or less"
    )
