"""Command: create a coordinate-motion assembly from the selected solid (opens the task panel)."""

from __future__ import annotations

import FreeCAD
import FreeCADGui

from coordasm_wb import resources
from coordasm_wb.commands.common import selected_objects, show_error


def _usable_base(o) -> bool:
    if o.isDerivedFrom("Mesh::Feature"):
        return True
    shape = getattr(o, "Shape", None)
    return shape is not None and not shape.isNull() and bool(shape.Solids)


class CommandCreate:
    def GetResources(self):
        return {
            "Pixmap": resources.icon("CoordAsm_Create"),
            "MenuText": "Create assembly",
            "ToolTip": "Split the selected solid (Part object, PartDesign Body or Mesh) into parts that come "
            "apart by one coordinate motion: every part along its own direction. With 2-6 "
            "solids selected (beams, boards that meet): one part per member",
        }

    def IsActive(self):
        sel = selected_objects()  # several objects: Activated says which one is not a solid, if any
        return len(sel) >= 2 or (len(sel) == 1 and _usable_base(sel[0]))

    def Activated(self):
        try:  # the panel asks core for the member axes: too many members, members that do not meet fail here
            panel, what = _panel_for_selection()
        except (ValueError, RuntimeError) as exc:  # core's InputError is a ValueError; CoreUnavailable: no venv
            show_error("create", exc)
            return
        FreeCADGui.Control.showDialog(panel)
        FreeCAD.Console.PrintLog(f"CoordAsm: create panel opened on {what}\n")


def not_a_member(o) -> str | None:
    """Why `o` cannot be a joint's member (one line naming it and the fix), or None for a solid."""
    if o.isDerivedFrom("Mesh::Feature"):
        return (
            f"{o.Label} is a mesh, not a solid: a joint takes 2-6 solids; convert it (Part > Create shape from "
            "mesh, then Part > Convert to solid) or select it alone to split it"
        )
    shape = getattr(o, "Shape", None)
    if shape is None or shape.isNull():
        return f"{o.Label} has no shape: a joint takes 2-6 solids; select only solids"
    if not shape.Solids:
        return (
            f"{o.Label} is not a solid (its shape type is {shape.ShapeType}): a joint takes 2-6 solids; select only "
            "solids"
        )
    return None


def _panel_for_selection():
    """(TaskCreate, what it works on): a joint panel for 2 or more objects (all solids: ValueError naming the
    first that is not), else the panel for the one object."""
    from coordasm_wb.taskpanels.task_create import TaskCreate

    sel = FreeCADGui.Selection.getSelectionEx()
    if len(sel) >= 2:  # 2-6 solids that meet: a joint, one part per member
        objects = [s.Object for s in sel]
        why = next((w for w in map(not_a_member, objects) if w), None)
        if why:
            raise ValueError(why)
        return TaskCreate(members=objects), "the members " + ", ".join(o.Label for o in objects)
    base = sel[0].Object
    # faces picked on the base become protected regions
    faces = [n for s in sel if s.Object == base for n in s.SubElementNames if n.startswith("Face")]
    return TaskCreate(base=base, protected=[(base, faces)] if faces else None), base.Label
