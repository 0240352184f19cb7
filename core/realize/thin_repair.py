"""Repairs of teeth that made thin material (core.fabrication.thickness; docs/design.md, "Thin
material: the measure and the rule").  Lengths in mm.

A thin spot next to a tooth is a skin between the tooth's prism and the part's surface, or the
tooth itself.  The repair pulls back the prism's side (or cap) that faces the spot by tau, which
thickens that skin by tau; a tooth that would get narrower or shallower than tau is dropped.
"""

from __future__ import annotations

import copy
from typing import Callable

import numpy as np

from core.fabrication.thickness import ThinReport
from core.model.interface import InterfaceModel, Tooth

MIN_SPOT_SHARE = 0.002  # a spot smaller than 0.2 % of its part's area is not worth a tooth


def facing_side(tooth: Tooth, normal: np.ndarray, owner_is_i: bool, spot: np.ndarray) -> tuple[str, float]:
    """The prism's side or cap nearest `spot`: ("u" | "v" | "depth", the sign of the spot's u or v
    coordinate; +1 for the cap)."""
    v_axis = np.cross(normal, tooth.axis_u)
    sweep = -normal if owner_is_i else normal
    d = spot - tooth.center
    u, v, w = d @ tooth.axis_u, d @ v_axis, d @ sweep
    # how far the spot lies beyond each side of the prism (negative: inside that slab)
    beyond = {"u": abs(u) - tooth.half_u, "v": abs(v) - tooth.half_v, "depth": w - tooth.depth}
    side = max(beyond, key=beyond.get)
    return side, float(np.sign(u) if side == "u" else np.sign(v) if side == "v" else 1.0)


def pull_back(tooth: Tooth, normal: np.ndarray, owner_is_i: bool, spot: np.ndarray, tau: float) -> Tooth | None:
    """The tooth with the side or cap nearest `spot` moved back by tau, or None when that leaves it
    narrower or shallower than tau (then it is dropped)."""
    side, sign = facing_side(tooth, normal, owner_is_i, spot)
    t = copy.deepcopy(tooth)
    if side == "depth":
        t.depth -= tau
    elif side == "u":
        t.half_u -= tau / 2
        t.center = t.center - sign * tau / 2 * t.axis_u
    else:
        t.half_v -= tau / 2
        t.center = t.center - sign * tau / 2 * np.cross(normal, tooth.axis_u)
    if min(2 * t.half_u, 2 * t.half_v, t.depth) < tau:
        return None
    return t


def repair_thin(
    model: InterfaceModel, report: ThinReport, tooth_near: Callable[[np.ndarray], tuple[int, int] | None]
) -> tuple[InterfaceModel, list[dict]] | None:
    """A model whose teeth next to the thin spots of the parts that break the rule are pulled back
    or dropped, with the log of changes; None when the thin material beside teeth is too little to
    bring some part within the rule (cone faces made the rest: the candidate is rejected).  tooth_near(point) -> (pair index, tooth index) or None."""
    bad = [p for p in report.parts if p.excess > report.max_excess]
    targets: dict[tuple[int, int], np.ndarray] = {}
    for p in bad:
        by_teeth = 0.0
        for spot in p.spots:
            near = tooth_near(np.asarray(spot.point)) if spot.share >= MIN_SPOT_SHARE else None
            if near is not None:
                by_teeth += spot.share
                targets.setdefault(near, np.asarray(spot.point))
        # even with every thin spot beside a tooth gone the part would break the rule: the cone
        # faces (or spots too small to place) made too much of it, and no tooth repair can help
        if p.excess - by_teeth > report.max_excess:
            return None
    if not targets:
        return None
    m = copy.deepcopy(model)
    log, drops = [], []
    for (pi, ti), spot in targets.items():
        pair = m.pairs[pi]
        new = pull_back(pair.teeth[ti], pair.normal, pair.teeth[ti].owner == pair.i, spot, report.tau)
        where = {"pair": [pair.i + 1, pair.j + 1], "tooth": ti, "spot": spot.tolist()}
        if new is None:
            drops.append((pi, ti))
            log.append({**where, "action": "dropped (pulling it back would leave it thinner than tau)"})
        else:
            pair.teeth[ti] = new
            log.append(
                {**where, "action": f"pulled back by {report.tau:.4g} mm", "after": [new.half_u, new.half_v, new.depth]}
            )
    for pi, ti in sorted(drops, reverse=True):
        del m.pairs[pi].teeth[ti]
    return m, log


def unlocks(shape, model: InterfaceModel, log: list[dict]) -> str | None:
    """Why a repaired model that dropped a tooth no longer has a unique coordinate motion (Algorithm 1
    on contacts rebuilt from its teeth), or None (no tooth dropped, or the model still locks, or the
    test could not tell).  Rebuilding such a model and verifying its parts costs seconds and ends in
    "not unique"; this test costs about 0.2 s (joint_corner in cnc3)."""
    if not any(c["action"].startswith("dropped") for c in log):
        return None
    from core.kinematic_design.kinematic import verify_result_model

    rep = verify_result_model(shape, model)
    return rep["reason"] if rep.get("unique_coordinate_motion") is False else None
