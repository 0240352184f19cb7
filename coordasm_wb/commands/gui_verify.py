"""Command: verify the selected parts (or an assembly) and colour their contact faces."""

from __future__ import annotations

import FreeCADGui

from coordasm_wb import resources
from coordasm_wb.commands.common import selected_assembly, selected_objects, show_error


class CommandVerify:
    def GetResources(self):
        return {
            "Pixmap": resources.icon("CoordAsm_Verify"),
            "MenuText": "Verify motion",
            "ToolTip": "Does the selection come apart by a unique coordinate motion? Colours every contact "
            "face sliding (blue), separating (green) or blocking (red) and shows the report",
        }

    def IsActive(self):
        return selected_assembly() is not None or len(selected_objects()) >= 2

    def Activated(self):
        from coordasm_wb.taskpanels.task_verify import TaskVerify

        asm = selected_assembly()
        objects = [asm] if asm is not None else selected_objects()
        try:
            panel = TaskVerify(objects)
        except Exception as exc:  # bad selection or missing pipeline: say so, keep FreeCAD running
            show_error("verify", exc)
            return
        FreeCADGui.Control.showDialog(panel)
