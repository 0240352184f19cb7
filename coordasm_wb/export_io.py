"""File > Export hook (registered in Init.py with FreeCAD.addExportType): STEP with part names and colours."""

from __future__ import annotations


def export(objects, filename):
    """Called by FreeCAD with the selected objects; CoordAsm assemblies expand to their parts."""
    from coordasm_wb.make.export import export_step

    return export_step(objects, filename)
