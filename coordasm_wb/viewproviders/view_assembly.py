"""View provider of the coordinate-motion assembly (kept in saved GUI files: keep the path stable)."""

from __future__ import annotations

import FreeCADGui

from coordasm_wb import resources

EMPTY_MODE = "Assembly"  # draws nothing itself: the child parts are the picture


class ViewProviderAssembly:
    def __init__(self, vobj):
        # no Gui::ViewProviderGroupExtensionPython: on a Part feature it forces every child visible (a part
        # could not be hidden); claimChildren below nests the parts in the tree, onDelete removes them
        vobj.Proxy = self

    def attach(self, vobj):
        from pivy import coin

        self.Object = vobj.Object
        vobj.addDisplayMode(coin.SoGroup(), EMPTY_MODE)

    def getDisplayModes(self, vobj):
        return [EMPTY_MODE]

    def getDefaultDisplayMode(self):
        return EMPTY_MODE

    def setDisplayMode(self, mode):
        return mode

    def getIcon(self):
        obj = getattr(self, "Object", None)
        if obj is not None and "Invalid" in obj.State:
            return resources.icon("CoordAsm_AssemblyError")
        return resources.icon("CoordAsm_Assembly")

    def onChanged(self, vobj, prop):
        """Hiding/showing the assembly hides/shows its parts (it draws nothing itself)."""
        obj = getattr(vobj, "Object", None)
        if prop != "Visibility" or obj is None or obj.Document.Restoring:
            return  # while a file loads, every part keeps its own saved visibility
        for child in obj.Group:
            if child.ViewObject is not None and child.ViewObject.Visibility != vobj.Visibility:
                child.ViewObject.Visibility = vobj.Visibility

    def doubleClicked(self, vobj):
        FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0)
        return True

    def setupContextMenu(self, vobj, menu):
        from PySide import QtGui

        for text, cmd in (
            ("Edit design…", "edit"),
            ("Verify", "CoordAsm_Verify"),
            ("Animate disassembly", "CoordAsm_Animate"),
        ):
            action = menu.addAction(QtGui.QIcon(resources.icon("CoordAsm_Create")), text)
            if cmd == "edit":
                action.triggered.connect(lambda o=vobj.Object: FreeCADGui.ActiveDocument.setEdit(o.Name, 0))
            else:
                action.triggered.connect(lambda c=cmd: FreeCADGui.runCommand(c))

    def setEdit(self, vobj, mode=0):
        if mode != 0:
            return None  # let FreeCAD handle the transform dragger etc.
        from coordasm_wb.taskpanels.task_create import TaskCreate

        FreeCADGui.Control.showDialog(TaskCreate(obj=vobj.Object))
        return True

    def unsetEdit(self, vobj, mode=0):
        if mode != 0:
            return None
        FreeCADGui.Control.closeDialog()
        return True

    def onDelete(self, vobj, subelements):
        """Deleting the assembly shows the base (or the members) again; the object deletes its parts
        (coordasm_wb.objects.assembly.remove_parts, also run when a script deletes it)."""
        obj = vobj.Object
        from coordasm_wb.objects.assembly import remove_parts

        remove_parts(obj)
        for base in [obj.Base, *obj.Members]:  # a joint's members come back too
            if base is not None and base.ViewObject is not None:
                base.ViewObject.Visibility = True
        return True

    def claimChildren(self):
        obj = getattr(self, "Object", None)
        return list(obj.Group) if obj is not None else []

    def dumps(self):
        return None

    def loads(self, state):
        return None

    __getstate__ = dumps
    __setstate__ = loads


def attach(obj) -> None:
    """Our view provider on an assembly's view object (the gui_hooks.attach_view_provider of the GUI)."""
    if obj.ViewObject is None:
        return
    if not isinstance(getattr(obj.ViewObject, "Proxy", None), ViewProviderAssembly):
        ViewProviderAssembly(obj.ViewObject)
    if EMPTY_MODE in obj.ViewObject.listDisplayModes():
        obj.ViewObject.DisplayMode = EMPTY_MODE  # else the compound is drawn over the parts (z-fighting)


def process_events() -> None:
    from PySide import QtGui

    QtGui.QApplication.processEvents()


def set_face_colors(obj, colors) -> None:
    """Per-face colours (list of RGB, one per face of obj.Shape) on a part's view object."""
    vo = obj.ViewObject
    if vo is None:
        return
    vo.DiffuseColor = [tuple(c)[:3] + (0.0,) for c in colors]
