"""Helpers shared by the GUI commands: selection, error dialogs."""

from __future__ import annotations

import FreeCAD
import FreeCADGui

from coordasm_wb.make.verify import is_assembly


def selected_objects() -> list:
    return [s.Object for s in FreeCADGui.Selection.getSelectionEx()]


def selected_assembly():
    """The selected assembly, or the assembly owning a selected part, or None."""
    for o in selected_objects():
        if is_assembly(o):
            return o
        for parent in o.InList:
            if is_assembly(parent):
                return parent
    return None


def show_error(title: str, exc: BaseException) -> None:
    """A message box in the GUI and the same line in the report view; the traceback goes to the log."""
    import traceback

    from PySide import QtGui as QtWidgets  # FreeCAD's shim: its QtGui holds the widgets too

    text = str(exc).strip() or type(exc).__name__
    FreeCAD.Console.PrintError(f"CoordAsm: {title}: {text}\n")
    FreeCAD.Console.PrintLog(traceback.format_exc())
    QtWidgets.QMessageBox.warning(FreeCADGui.getMainWindow(), f"CoordAsm: {title}", text)
