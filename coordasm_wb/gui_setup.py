"""What InitGui.py's workbench class delegates to: icon, commands, toolbar, menu, preference page."""

from __future__ import annotations

import FreeCAD
import FreeCADGui

from coordasm_wb import resources

COMMANDS = ["CoordAsm_Create", "CoordAsm_Verify", "CoordAsm_Animate"]
EXPORT_COMMANDS = ["CoordAsm_ExportSTEP", "CoordAsm_ExportIGES", "CoordAsm_ExportSTL"]

_registered = False


def workbench_icon() -> str:
    return resources.icon("CoordAsm_Workbench")


def register_commands() -> None:
    """Add the commands once (FreeCADGui.addCommand refuses duplicates silently but logs)."""
    global _registered
    if _registered:
        return
    from coordasm_wb.commands import gui_animate, gui_create, gui_export, gui_verify

    FreeCADGui.addCommand("CoordAsm_Create", gui_create.CommandCreate())
    FreeCADGui.addCommand("CoordAsm_Verify", gui_verify.CommandVerify())
    FreeCADGui.addCommand("CoordAsm_Animate", gui_animate.CommandAnimate())
    for fmt in ("STEP", "IGES", "STL"):
        FreeCADGui.addCommand(f"CoordAsm_Export{fmt}", gui_export.CommandExport(fmt))
    _registered = True


def install_hooks() -> None:
    """Give the App side (coordasm_wb.gui_hooks) the GUI's face painting, view provider and event loop."""
    from coordasm_wb import gui_hooks
    from coordasm_wb.viewproviders import view_assembly

    gui_hooks.install(
        gui_hooks.GuiHooks(
            paint_faces=view_assembly.set_face_colors,
            attach_view_provider=view_assembly.attach,
            process_events=view_assembly.process_events,
        )
    )


def initialize(workbench) -> None:
    register_commands()
    workbench.appendToolbar("CoordAsm", COMMANDS + EXPORT_COMMANDS)
    workbench.appendMenu("&CoordAsm", COMMANDS)
    workbench.appendMenu(["&CoordAsm", "Export"], EXPORT_COMMANDS)
    FreeCADGui.addPreferencePage(resources.ui("preferences"), "CoordAsm")
    FreeCADGui.addIconPath(resources.icon("x").rsplit("/", 1)[0])


def activated() -> None:
    """Say once per session which environment is in use, or exactly what is missing."""
    from coordasm_wb import env

    state = env.setup()
    if state.ok:
        FreeCAD.Console.PrintMessage(env.report_message(state))
    else:
        FreeCAD.Console.PrintError(env.report_message(state))
