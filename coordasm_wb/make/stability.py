"""`stability`: core.stability on FreeCAD objects, with an optional per-face colouring by contact force."""

from __future__ import annotations

import FreeCAD

from coordasm_wb import gui_hooks
from coordasm_wb.make.verify import analysis_inputs


def stability(
    objects, up=(0.0, 0.0, 1.0), friction: float = 0.4, directions=None, gap: float | None = None, color: bool = False
) -> dict:
    """Does this assembly hold under gravity along -up?

    objects: one CoordAsm assembly or several solid objects (as verify).  up: the upward direction;
    friction: Coulomb mu for the verdict; directions: one per part (default the assembly's; zero = held);
    gap: mm, default the assembly's Clearance.  color: in the GUI, colour each face by the normal force its
    contact points carry (blue low, red high, grey none).  Returns core.stability's report as a dict plus
    "face_forces": {object name: [force per face]} and "objects"."""
    from coordasm_wb import env

    core_stability = env.require_stage("core.physics.stability", "stability analysis").stability
    parts, solids, directions, gap = analysis_inputs(objects, directions, gap)
    report = core_stability(solids, directions=directions, up=tuple(up), friction=float(friction), gap=gap)
    out = report.to_dict()
    loads = report.face_forces()
    top = max(loads.values(), default=0.0)
    per_face = [[loads.get((k, f), 0.0) for f in range(len(o.Shape.Solids[0].Faces))] for k, o in enumerate(parts)]
    out["face_forces"] = {o.Name: row for o, row in zip(parts, per_face)}
    out["objects"] = [o.Name for o in parts]
    if color and FreeCAD.GuiUp:
        from core.colours import NO_CONTACT, force_colour  # the scale of `coordasm render`'s contact_forces.png

        for o, row in zip(parts, per_face):
            gui_hooks.paint_faces(o, [force_colour(v / top) if v > 0 and top > 0 else NO_CONTACT for v in row])
    return out
