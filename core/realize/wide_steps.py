"""Separating steps at wider angles, for cone faces whose 60 deg steps leave the part thin (docs/design.md
section 7, "Wider steps").

A cone plane meeting a curved surface at theta leaves a wedge of strip tau cot(theta) on the acute side;
thin_steps gives the wedge to the neighbour only below MAX_ANGLE = 60 deg.  On a pumpkin's ribs or a
teddy's fused spheres many crossings lie at 60-80 deg: their strips (up to 0.58 tau wide on both faces,
along every cut line) keep a part above the rule's 2 points after the 60 deg steps (pumpkin at the rule's
centre: 3.8 %).  Here the steps are planned again with the wedges below each of WIDER_ANGLES, and the
first plan whose bare cones with steps keep the rule itself (not just the pre-screen's allowance) is
screened with the candidate's teeth.  Only candidates the pre-screen refuses with the 60 deg steps (or
without them) are retried, so every design that was valid stays identical.  Lengths in mm.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from core.fabrication.thickness import MAX_EXCESS
from core.model.cones import ConePartition
from core.model.interface import InterfaceModel, SeparatingStep
from core.realize.thin_steps import has_interior, loser_rows, clear_teeth, plan_steps, stepped_bare_excess

CHAIN_GAP = 0.05  # S's of two steps closer than this share of tau touch (see unchained)
WIDER_ANGLES = (75.0, 80.0)  # tried in this order; above 80 deg the strips are < 0.18 tau and the steps only
# multiply (pumpkin: 12 steps at 60, 18 at 75, 24 at 80 deg)


@dataclass
class WiderPlan:
    """Steps for the wedges below `angle` deg, and the worst part's excess (fraction) of the bare cones with them."""

    angle: float
    steps: list[SeparatingStep]
    stepped_excess: float


def wider_plan(shape, partition: ConePartition, tau: float) -> WiderPlan | None:
    """The plan of the first of WIDER_ANGLES whose steps make `partition`'s bare cone faces keep the
    thin rule on `shape`, or None; computed once per shape, centre, directions and tau (every candidate
    of a design shares its cones)."""
    key = (id(shape), partition.center.tobytes(), partition.directions.tobytes(), float(tau))
    if key in _WIDER and _WIDER[key][0] is shape:
        return _WIDER[key][1]
    found = None
    for angle in WIDER_ANGLES:
        steps = unchained(partition, plan_steps(shape, partition, tau, max_angle=angle), CHAIN_GAP * tau)
        excess = stepped_bare_excess(shape, partition, steps, tau)
        if excess <= MAX_EXCESS:
            found = WiderPlan(angle, steps, excess)
            break
    if len(_WIDER) >= 4:
        _WIDER.pop(next(iter(_WIDER)))
    _WIDER[key] = (shape, found)  # the shape is kept so its id is not reused while cached
    return found


_WIDER: dict[tuple, tuple] = {}


def _piece(partition: ConePartition, step: SeparatingStep, grow: float) -> tuple[np.ndarray, np.ndarray]:
    """S = F_loser & W of `step` as rows a.x <= b, every face moved out by `grow` mm."""
    fa, fb = loser_rows(partition, step, 0.0, 0.0)
    return np.vstack([step.normals, fa]), np.concatenate([step.offsets, fb]) + grow


def _blocks(partition: ConePartition, first: SeparatingStep, later: SeparatingStep) -> bool:
    """Would the two steps' S's, touching across the plane between their losers' cones, block the motion?
    S of `first` (loser A, now the gainer B's) against S of `later` (loser K, now G's) across Pi_AK, normal
    n into A: the B-G face separates or slides when (t_B - t_G).n >= 0.  Steps of one loser are kept apart
    by step_polytopes; losers that are not neighbours count as blocking (no plane to judge by)."""
    a, k = first.loser, later.loser
    if a == k:
        return False
    if k not in partition.neighbours(a):
        return True
    d = partition.directions
    rel = (d[first.gainer] - d[later.gainer]) @ partition.pair_normal(a, k)
    return bool(rel < -1e-9 * float(np.abs(d).max()))


def unchained(partition: ConePartition, steps: list[SeparatingStep], gap: float) -> list[SeparatingStep]:
    """`steps` without those whose S lies within `gap` mm of an earlier kept step's S where the face
    between them would block the motion (_blocks).  Wide wedges along two cut lines meet near the lines'
    junctions, and two S's then touch across a cone plane their steps were not built for (pumpkin, octa6,
    80 deg steps: a +x part's S given to +y against the -z part's S given to +x: 6 blocking contacts)."""
    kept: list[SeparatingStep] = []
    pieces: list[tuple] = []
    for st in steps:
        mine = _piece(partition, st, gap / 2)
        clash = any(
            _blocks(partition, k, st) and has_interior(np.vstack([mine[0], p[0]]), np.concatenate([mine[1], p[1]]))
            for k, p in zip(kept, pieces)
        )
        if not clash:
            kept.append(st)
            pieces.append(mine)
    return kept


def retry_wider(shape, model: InterfaceModel, partition: ConePartition, tau: float, screen, verdict: tuple):
    """thin_steps.retry_with_steps's `verdict` (record, model, reason, rounds), or screen(model with the first
    wider plan's steps) when the bare cone faces break the rule (the record has "separating_steps") and the
    60 deg steps do not keep it: the pre-screen refused the candidate, or it passed its allowance with steps
    whose bare cones alone leave more than the rule's 2 points (the final rule would refuse it).  Falls back
    to `verdict` when the wider steps are refused and the 60 deg ones were not.  `model` is the candidate
    as the kinematic stage gave it."""
    from core.realize.thin_steps import bare_plan

    record, _, reason, _ = verdict
    if "separating_steps" not in record or model.steps:
        return verdict
    sixty = bare_plan(shape, partition, tau)
    if reason is None and sixty.stepped_ok:
        return verdict
    found = wider_plan(shape, partition, tau)
    if found is None:
        record["separating_steps"]["wider"] = {"angles": list(WIDER_ANGLES), "kept_rule": False}
        return verdict
    stepped = copy.deepcopy(model)
    stepped.steps = found.steps
    cleared = clear_teeth(stepped, tau)
    new_record, new_model, new_reason, used = screen(stepped)
    if new_reason is not None and reason is None:
        record["separating_steps"]["wider"] = {"angle": found.angle, "refused": new_reason}
        return verdict
    new_record["separating_steps"] = {
        "steps": len(found.steps),
        "built": True,
        "max_angle": found.angle,
        "stepped_bare_excess": found.stepped_excess,
        "at_60_deg": record["separating_steps"] | {"reason": reason},
        "teeth_moved": cleared,
    }
    return new_record, new_model, new_reason, used
