"""cnc3 for the held node (core.joints.held_node built with tool_radius R): setups by construction, then
the independent checker (core.fabrication.cnc3.check_assembly) on the final parts.

Setups (tool axes d, the tool comes from +d; unit vectors in the model frame):
* H (the held part): one per line of beam directions, along the first beam on it.  Each mortise's walls,
  ceiling, floor and rounds are parallel to its beam t_k, so they are walls and rounds of the setup along
  t_k; opposite beams share one through mortise, cut from one side.
* Beam k: -t_k (its shoulder on the post face is a floor, the tenon's sides and rounds are walls and
  convex rounds), and per cycle neighbour j the outward normal (t_j - t_k)/|t_j - t_k| of their cone
  plane (the plane and a tooth's cap are floors, the tooth's and the pocket's sides are walls; the teeth
  span the tenon's height, so a pocket has no inside corner along that axis).
* A partition that chooses its own setups gives them in node.setups (the flat cross: +-a and -t_k per
  rail, core.joints.flat_cross; the board joint).
A part with more than max_setups of them is refused with one line.  Lengths in mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.joints.held_node import HeldNode
from core.side_process import SideTask

PARALLEL = 1 - 1e-9  # cosine above which two tool axes are one line


def held_setups(node: HeldNode) -> list[list[np.ndarray]]:
    """Per part its setups (module docstring), in part order."""
    d = node.directions
    beams = [k for k in range(len(d)) if k != node.held]
    t = {k: d[k] / np.linalg.norm(d[k]) for k in beams}
    out: list[list[np.ndarray]] = []
    for k in range(len(d)):
        axes: list[np.ndarray] = []
        if k == node.held:
            cands = [t[b] for b in beams]
        else:
            nbrs = [b if a == k else a for a, b in node.edges if k in (a, b) and node.held not in (a, b)]
            cands = [-t[k]] + [(t[j] - t[k]) / np.linalg.norm(t[j] - t[k]) for j in nbrs]
        # H: a through mortise is cut from one side, so opposite beams share a setup
        line = k == node.held
        for v in cands:
            if not any((abs(float(v @ a)) if line else float(v @ a)) >= PARALLEL for a in axes):
                axes.append(v)
        out.append(axes)
    return out


@dataclass
class HeldCheck:
    """held_check's answer: per part its setups, and the checker running beside the other checks, or the
    refusal (a core.process.cnc3.Machining) when a part needs too many setups."""

    setups: list[list[np.ndarray]]
    task: SideTask | None = None
    refusal: Any = None

    def cancel(self) -> None:
        """The design failed before its verdict was asked for: stop the checker."""
        if self.task is not None:
            self.task.cancel()


def held_check(node: HeldNode, shape, process) -> HeldCheck:
    """The setups by construction, and core.fabrication.cnc3.check_assembly of the final parts started in a
    forked child (core.side_process.SideTask, docs/design.md section 17.7); a one-line refusal instead when a
    part needs more than --max-setups."""
    from core.fabrication.cnc3 import check_assembly
    from core.process.cnc3 import Machining

    setups = node.setups if node.setups is not None else held_setups(node)
    counts = [len(s) for s in setups]
    worst = int(np.argmax(counts))
    if counts[worst] > process.max_setups:
        return HeldCheck(
            setups,
            refusal=Machining(
                False,
                f"cnc3: part {worst + 1} needs {counts[worst]} setups > --max-setups "
                f"{process.max_setups} (one per cone neighbour and one for its tenon); raise "
                "--max-setups",
                stop=True,
            ),
        )
    as_lists = [[v.tolist() for v in s] for s in setups]
    task = SideTask(check_assembly, list(node.parts), shape, as_lists, process.tool_radius, process.clearance)
    return HeldCheck(setups, task)


def machine_held(node: HeldNode, nominal_parts, process, shape_volume: float, check: HeldCheck):
    """core.process.cnc3.Machining of the held node's final parts (node.parts) from held_check's run: setups by
    construction, the checker's verdict per part, and the volumes (shape, nominal parts, final parts)."""
    from core.process.cnc3 import checked_machining, machining_volumes
    from core.process.setups import bed_area

    if check.task is None:
        return check.refusal
    report = check.task.result()
    setups = check.setups
    counts = [len(s) for s in setups]
    parts = node.parts
    # the mortises' rounds: H's and the tenons'; a board joint's nominal parts have no dogbones, housed beams'
    # no rounded arrises: the record gives their volume
    missing = float(node.record.get("dogbone_volume_mm3", 0.0)) + float(node.record.get("arris_round_volume_mm3", 0.0))
    volumes = machining_volumes(shape_volume, nominal_parts, parts, missing)
    per_part = []
    for i, (part, s, pc) in enumerate(zip(parts, setups, report.parts)):
        per_part.append(
            {
                "part": i + 1,
                "setups": [v.tolist() for v in s],
                "tool_radius": process.tool_radius,
                "max_setups": process.max_setups,
                "clearance": process.clearance,
                "cut_area_per_setup": [float(a) for a in pc.cut_area_per_setup],
                "bed_area_per_setup": [bed_area(part, v) for v in s],
                "cut_area": float(pc.cut_area),
                "mortise_round_radius": process.tool_radius,
                # inside corners along a tool axis are rounds by construction, except where the partition made
                # dogbones (a board joint's finger slots)
                "dogbones": node.dogbones[i] if node.dogbones is not None else [],
                "check_ok": bool(pc.ok),
                "check": pc.to_dict(),
            }
        )
    return checked_machining(report, per_part, [], max(counts), process, volumes)
