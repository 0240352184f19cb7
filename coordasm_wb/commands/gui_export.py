"""Commands: export the selected assembly (or parts) to STEP, IGES or STL."""

from __future__ import annotations

import os

import FreeCAD
import FreeCADGui

from coordasm_wb import resources
from coordasm_wb.commands.common import selected_assembly, selected_objects, show_error

FILTERS = {
    "STEP": "STEP with part names and colours (*.step *.stp)",
    "IGES": "IGES (*.iges *.igs)",
    "STL": "STL mesh (*.stl)",
}
SUFFIX = {"STEP": ".step", "IGES": ".iges", "STL": ".stl"}


class CommandExport:
    def __init__(self, fmt: str):
        self.fmt = fmt

    def GetResources(self):
        return {
            "Pixmap": resources.icon(f"CoordAsm_Export{self.fmt}"),
            "MenuText": f"Export {self.fmt}",
            "ToolTip": f"Write the parts of the selected assembly to {FILTERS[self.fmt]}",
        }

    def IsActive(self):
        return selected_assembly() is not None or bool(selected_objects())

    def Activated(self):
        from PySide import QtGui as QtWidgets  # FreeCAD's shim: its QtGui holds the widgets too

        from coordasm_wb.make import export

        asm = selected_assembly()
        objects = [asm] if asm is not None else selected_objects()
        name = (asm.Label if asm is not None else objects[0].Label).replace(" ", "_")
        start = os.path.join(
            os.path.dirname(FreeCAD.ActiveDocument.FileName or "") or os.path.expanduser("~"), name + SUFFIX[self.fmt]
        )
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            FreeCADGui.getMainWindow(), f"Export {self.fmt}", start, FILTERS[self.fmt]
        )
        if not path:
            return
        if not os.path.splitext(path)[1]:
            path += SUFFIX[self.fmt]
        try:
            if self.fmt == "STEP":
                written = [export.export_step(objects, path)]
            elif self.fmt == "IGES":
                written = [export.export_iges(objects, path)]
            else:
                per_part = (
                    QtWidgets.QMessageBox.question(
                        FreeCADGui.getMainWindow(),
                        "Export STL",
                        "One STL file per part (for printing)?",
                        QtWidgets.QMessageBox.Yes | QtWidgets.QMessageBox.No,
                    )
                    == QtWidgets.QMessageBox.Yes
                )
                written = export.export_stl(objects, path, per_part=per_part)
        except Exception as exc:
            show_error(f"export {self.fmt}", exc)
            return
        FreeCAD.Console.PrintMessage("CoordAsm: wrote " + ", ".join(written) + "\n")
