# CoordAsm, FreeCAD start-up (GUI side).  exec()'d by FreeCAD like Init.py: keep it tiny.


class CoordAsmWorkbench(Workbench):  # noqa: F821 - Workbench is provided by FreeCAD's exec namespace
    MenuText = "CoordAsm"
    ToolTip = "Coordinate-motion assemblies: split a solid into parts that come apart by exactly one motion"

    def __init__(self):
        import coordasm_wb.gui_setup

        self.__class__.Icon = coordasm_wb.gui_setup.workbench_icon()

    def Initialize(self):
        import coordasm_wb.gui_setup

        coordasm_wb.gui_setup.initialize(self)

    def Activated(self):
        import coordasm_wb.gui_setup

        coordasm_wb.gui_setup.activated()

    def GetClassName(self):
        return "Gui::PythonWorkbench"


def _coordasm_gui_init():
    # at GUI start, not on workbench activation: a file with assemblies may be opened before that
    import coordasm_wb.gui_setup

    coordasm_wb.gui_setup.install_hooks()


_coordasm_gui_init()
Gui.addWorkbench(CoordAsmWorkbench())  # noqa: F821
