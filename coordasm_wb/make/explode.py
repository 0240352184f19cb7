"""`explode`: move an assembly's parts along its disassembly motion (the animation, and exploded views)."""

from __future__ import annotations

import json
import math

import FreeCAD

from coordasm_wb import preferences
from coordasm_wb.objects.assembly import parts_of


def motion_of(assembly) -> list[tuple["FreeCAD.Vector", "FreeCAD.Vector"]]:
    """Per part (translation direction, rotation vector), scaled so the largest translation is 1.

    A design moves every part along its own direction at the same time (coordinate motion), so the
    directions are the motion (a zero direction: that part stays put); without directions the verifier's
    motion from the Report is used.
    """
    kids = parts_of(assembly)
    dirs = list(assembly.Directions)
    if len(dirs) == len(kids) and any(d.Length > 0 for d in dirs):
        twists = [(FreeCAD.Vector(d), FreeCAD.Vector()) for d in dirs]
    else:
        report = json.loads(assembly.Report or "{}")
        motion = (report.get("verification") or report).get("motion")
        if not motion or len(motion) != len(kids):
            raise ValueError(f"{assembly.Label} has no disassembly motion yet ({assembly.Status})")
        twists = [(FreeCAD.Vector(*m[:3]), FreeCAD.Vector(*m[3:6])) for m in motion]
    scale = max(t.Length for t, _ in twists) or 1.0
    return [(t * (1.0 / scale), w * (1.0 / scale)) for t, w in twists]


def explode(assembly, fraction: float, distance: float | None = None) -> float:
    """Place every part `fraction` (0 = assembled, 1 = fully apart) along the motion; returns the distance.

    distance: mm travelled at fraction 1 by the fastest part; default ExplodeFactor (preference) times the
    bounding-box diagonal of the assembled parts.  Only Placements change, never the shapes.
    """
    kids = parts_of(assembly)
    if not kids:
        raise ValueError(f"{assembly.Label} has no parts yet; recompute it first")
    twists = motion_of(assembly)
    if distance is None:
        box = FreeCAD.BoundBox()
        for k in kids:
            b = k.Shape.copy()
            b.Placement = k.CoordAsmRest
            box.add(b.BoundBox)
        distance = float(preferences.get("ExplodeFactor")) * box.DiagonalLength
    s = float(fraction) * float(distance)
    for k, (t, w) in zip(kids, twists):
        angle = math.degrees(s * w.Length)  # w: rad per mm of travel of the fastest part
        rot = FreeCAD.Rotation(w, angle) if w.Length > 0 else FreeCAD.Rotation()
        move = FreeCAD.Placement(t * s, rot)
        k.Placement = move.multiply(k.CoordAsmRest)
        k.purgeTouched()  # an animation is not an edit: no recompute needed
    return float(distance)
