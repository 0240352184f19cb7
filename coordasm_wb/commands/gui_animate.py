"""Command: animate the disassembly of the selected assembly (slider and play button)."""

from __future__ import annotations

import FreeCADGui

from coordasm_wb import resources
from coordasm_wb.commands.common import selected_assembly, show_error


class CommandAnimate:
    def GetResources(self):
        return {
            "Pixmap": resources.icon("CoordAsm_Animate"),
            "MenuText": "Animate disassembly",
            "ToolTip": "Move the parts of the selected assembly along its disassembly motion",
        }

    def IsActive(self):
        asm = selected_assembly()
        return asm is not None and bool(asm.Group)

    def Activated(self):
        from coordasm_wb.taskpanels.task_animate import TaskAnimate

        try:
            panel = TaskAnimate(selected_assembly())
        except Exception as exc:
            show_error("animate", exc)
            return
        FreeCADGui.Control.showDialog(panel)
