"""Teeth the clearance leaves thinner than tau, widened (docs/design.md section 7, "Teeth the clearance
thins").  Lengths in mm.

With a clearance c each side wall of a tooth moves back by c/2, so a tooth w wide is built w - c wide.
Where the kinematic stage relaxed its margin (joint_tetra4: to tau / 2, its teeth 4.76 mm wide against
tau 4.66 mm) or a repair pulled a side back, a tooth between tau and tau + c wide comes out thinner than
tau, and its side walls are thin material (joint_tetra4 with C 0.2: 4.56 mm, five teeth, up to 1.5 % of a
part's area).  Pulling such a tooth back makes it thinner still, and dropping it unlocks the motion;
widening it about its centre to WIDEN x (tau + c) keeps its contacts and makes it thick, when the wider
tooth (with its hole's clearance) still lies in its half-slab and clear of the pair's other teeth.
"""

from __future__ import annotations

import copy

from core.model.cones import ConePartition
from core.model.interface import InterfaceModel, Tooth
from core.realize.teeth import footprint, slab_violation

WIDEN = 1.01  # 1 % over tau + c: the built tooth keeps tau against the rule's 2000-sample estimate


def built_too_thin(tooth: Tooth, tau: float, clearance: float) -> bool:
    """Is the tooth, once the clearance took c/2 off each side wall, narrower than tau?"""
    return 2 * min(tooth.half_u, tooth.half_v) - clearance < tau


def widen_thin_teeth(
    model: InterfaceModel, part: ConePartition, tau: float, clearance: float, margin: float
) -> tuple[InterfaceModel, list[dict]] | None:
    """A copy of `model` whose teeth built narrower than tau are widened to WIDEN x (tau + clearance), with
    the log of changes; None when no tooth is that thin or none of them has room.  margin: the half-slab
    margin the realization keeps (mm, > clearance / 2)."""
    half = WIDEN * (tau + clearance) / 2
    m = copy.deepcopy(model)
    log: list[dict] = []
    for pair in m.pairs:
        for k, t in enumerate(pair.teeth):
            if not built_too_thin(t, tau, clearance):
                continue
            wide = Tooth(t.center, t.axis_u, max(t.half_u, half), max(t.half_v, half), t.depth, t.owner)
            where = {"pair": [pair.i + 1, pair.j + 1], "tooth": k}
            others = [footprint(pair, o) for n, o in enumerate(pair.teeth) if n != k]
            if slab_violation(part, pair, wide, margin, grow=clearance / 2) > 1e-9 * max(1.0, margin):
                log.append({**where, "action": "kept thin: a wider tooth would leave its half-slab"})
            elif any(f.distance(footprint(pair, wide)) <= clearance for f in others):
                log.append({**where, "action": "kept thin: a wider tooth would meet another tooth of its pair"})
            else:
                pair.teeth[k] = wide
                log.append(
                    {
                        **where,
                        "action": f"widened to {2 * half:.4g} mm (the clearance leaves it {2 * half - clearance:.4g})",
                        "after": [wide.half_u, wide.half_v, wide.depth],
                    }
                )
    if not any(c["action"].startswith("widened") for c in log):
        return None
    return m, log
