"""`verify`: Algorithm 1 (core.verify) on FreeCAD objects, with per-face contact classes for colouring."""

from __future__ import annotations

import FreeCAD

from coordasm_wb import bridge, gui_hooks
from coordasm_wb.objects.assembly import TYPE, parts_of

# a face touching several regions shows its worst class
_RANK = {"none": 0, "sliding": 1, "separating": 2, "blocking": 3}


def is_assembly(obj) -> bool:
    return getattr(getattr(obj, "Proxy", None), "Type", None) == TYPE


def part_objects(objects) -> tuple[list, list | None]:
    """(part objects in part order, directions or None) of an assembly or a list of solid objects."""
    objects = list(objects if isinstance(objects, (list, tuple)) else [objects])
    if len(objects) == 1 and is_assembly(objects[0]):
        asm = objects[0]
        kids = parts_of(asm)
        if not kids:
            raise ValueError(f"{asm.Label} has no parts yet ({asm.Status}); recompute it first")
        return kids, bridge.triples(asm.Directions) if len(asm.Directions) == len(kids) else None
    parts = []
    for o in objects:
        if is_assembly(o):
            raise ValueError(f"select either one assembly ({o.Label}) or several parts, not both")
        shape = getattr(o, "Shape", None)
        if shape is None or not shape.Solids:
            raise ValueError(f"{o.Label} has no solid; verify needs solid parts")
        parts.append(o)
    if len(parts) < 2:
        raise ValueError(f"{len(parts)} part selected; select at least 2 solid parts, or one assembly")
    return parts, None


def analysis_inputs(objects, directions=None, gap: float | None = None) -> tuple[list, list, list | None, float]:
    """(part objects, labelled build123d solids, directions, gap mm) of an assembly or of loose solid objects,
    for the verify and stability analyses: directions default to the assembly's, gap to its Clearance."""
    parts, own_dirs = part_objects(objects)
    if gap is None:
        objs = list(objects if isinstance(objects, (list, tuple)) else [objects])
        gap = float(objs[0].Clearance.Value) if len(objs) == 1 and is_assembly(objs[0]) else 0.0
    directions = bridge.triples(bridge.vector_list(directions)) if directions is not None else own_dirs
    solids = []
    for o in parts:
        if len(o.Shape.Solids) != 1:
            raise ValueError(f"{o.Label} has {len(o.Shape.Solids)} solids; each part must be one solid")
        s = bridge.fc_to_b3d(o.Shape.Solids[0])
        s.label = o.Label
        solids.append(s)
    return parts, solids, directions, float(gap)


def verify(objects, directions=None, gap: float | None = None, color: bool = True) -> dict:
    """Does this assembly come apart by a unique coordinate motion?

    objects:    one CoordAsm assembly (its parts and directions are used) or several solid objects (part order
                = list order; each must be one solid).
    directions: optional, one per part, overriding the assembly's.
    gap:        mm, faces this far apart still count as in contact; default: the assembly's Clearance (its
                mating faces are that far apart), 0 for loose parts.
    color:      in the GUI, colour each part's faces sliding / separating / blocking (core.colours.CONTACT_COLOURS).
    Returns core.verify's report as a dict (docs/design.md section 5, "Interfaces other tools depend on")
    plus "face_classes": {object name: [class per face]} and "objects": the part object names in part order.
    """
    from coordasm_wb import env

    core_verify = env.require_stage("core.verifier", "verifier").verify
    parts, solids, directions, gap = analysis_inputs(objects, directions, gap)
    report = core_verify(solids, directions=directions, gap=gap)
    out = report.to_dict()
    classes = face_classes(parts, out.get("regions") or [])
    out["face_classes"] = {o.Name: c for o, c in zip(parts, classes)}
    out["objects"] = [o.Name for o in parts]
    if color and FreeCAD.GuiUp:
        color_faces(parts, classes)
    return out


def face_classes(parts, regions) -> list[list[str]]:
    """Per part, the contact class of each face ("none" when the face touches no other part)."""
    classes = [["none"] * len(o.Shape.Solids[0].Faces) for o in parts]
    for region in regions:
        cls = region.get("class")
        if cls is None:
            continue
        for part, face in zip((region["part_i"], region["part_j"]), region.get("faces", [])):
            row = classes[part]
            if 0 <= face < len(row) and _RANK[cls] > _RANK[row[face]]:
                row[face] = cls
    return classes


def class_colours(row: list[str]) -> list[tuple[float, float, float]]:
    """RGB per face for a row of face classes (core.colours: the same colours as core's pictures); faces
    without contact go neutral grey, so a part colour is never mistaken for a contact class."""
    from core.colours import CONTACT_COLOURS, NO_CONTACT

    return [NO_CONTACT if c == "none" else CONTACT_COLOURS[c] for c in row]


def color_faces(parts, classes) -> None:
    for o, row in zip(parts, classes):
        gui_hooks.paint_faces(o, class_colours(row))
