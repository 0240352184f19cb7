"""`stability`: core.stability on FreeCAD objects, with an optional per-face colouring by contact force."""
from __future__ import annotations

import FreeCAD

from coordasm_wb import bridge
from coordasm_wb.make.verify import is_assembly, part_objects

GREY = (0.8, 0.8, 0.8)


def _heat(x: float) -> tuple[float, float, float]:
    """0 -> blue, 1 -> red (the same scale as `coordasm render`'s contact_forces.png)."""
    return (0.15 + 0.8 * x, 0.2, 0.95 - 0.8 * x)


def stability(objects, up=(0.0, 0.0, 1.0), friction: float = 0.4, directions=None, gap: float | None = None,
              color: bool = False) -> dict:
    """Does this assembly hold under gravity along -up?

    objects: one CoordAsm assembly or several solid objects (as verify).  up: the upward direction;
    friction: Coulomb mu for the verdict; directions: one per part (default the assembly's; zero = held);
    gap: mm, default the assembly's Clearance.  color: in the GUI, colour each face by the normal force its
    contact points carry (blue low, red high, grey none).  Returns core.stability's report as a dict plus
    "face_forces": {object name: [force per face]} and "objects"."""
    from coordasm_wb import env

    core_stability = env.require_stage("core.physics.stability", "stability analysis").stability
    parts, own_dirs = part_objects(objects)
    objs = list(objects if isinstance(objects, (list, tuple)) else [objects])
    if gap is None:
        gap = float(objs[0].Clearance.Value) if len(objs) == 1 and is_assembly(objs[0]) else 0.0
    directions = bridge.triples(bridge.vector_list(directions)) if directions is not None else own_dirs
    solids = []
    for o in parts:
        if len(o.Shape.Solids) != 1:
            raise ValueError(f"{o.Label} has {len(o.Shape.Solids)} solids; each part must be one solid")
        s = bridge.fc_to_b3d(o.Shape.Solids[0])
        s.label = o.Label
        solids.append(s)
    report = core_stability(solids, directions=directions, up=tuple(up), friction=float(friction), gap=float(gap))
    out = report.to_dict()
    loads = report.face_forces()
    top = max(loads.values(), default=0.0)
    per_face = [[loads.get((k, f), 0.0) for f in range(len(o.Shape.Solids[0].Faces))] for k, o in enumerate(parts)]
    out["face_forces"] = {o.Name: row for o, row in zip(parts, per_face)}
    out["objects"] = [o.Name for o in parts]
    if color and FreeCAD.GuiUp:
        from coordasm_wb.viewproviders.view_assembly import set_face_colors

        for o, row in zip(parts, per_face):
            set_face_colors(o, [_heat(v / top) if v > 0 and top > 0 else GREY for v in row])
    return out
