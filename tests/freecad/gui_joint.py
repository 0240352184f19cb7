"""GUI test of joints from members (run inside FreeCAD under Xvfb, not by pytest directly):

    xvfb-run -a -s "-screen 0 1600x1000x24" freecad tests/freecad/gui_joint.py

Two coloured beams that meet in an L are selected, Create opens the panel with one row per member, OK designs
it: each part keeps its member's colour (ShapeColor) and label, the members are hidden, not deleted.  The
result goes to COORDASM_GUI_OUT/gui_joint_result.json; exit 0 only if every check passed.
"""

import json
import os
import sys
import tempfile
import time
import traceback

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui as QtWidgets  # FreeCAD's shim: its QtGui holds the widgets too

OUT = os.environ.get("COORDASM_GUI_OUT") or tempfile.mkdtemp(prefix="coordasm_gui_")
RESULT = {"steps": [], "ok": False}
TIMEOUT_S = float(os.environ.get("COORDASM_GUI_TIMEOUT", "150"))
COLOURS = {"Rail": (0.8, 0.3, 0.1), "Leg": (0.1, 0.6, 0.3)}


def log(msg):
    RESULT["steps"].append(msg)
    sys.stdout.write(f"GUIJOINT {msg}\n")
    sys.stdout.flush()


def finish(ok, error=None):
    RESULT["ok"] = bool(ok)
    if error:
        RESULT["error"] = error
    with open(os.path.join(OUT, "gui_joint_result.json"), "w") as fh:
        json.dump(RESULT, fh, indent=2)
    os._exit(0 if ok else 1)


def wait_until(cond, what, seconds):
    end = time.time() + seconds
    while time.time() < end:
        QtWidgets.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 100)
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def run():
    FreeCADGui.activateWorkbench("CoordAsmWorkbench")
    doc = FreeCAD.newDocument("GuiJoint")
    members = []
    for name, size in (("Rail", (250, 60, 60)), ("Leg", (60, 250, 60))):
        box = doc.addObject("Part::Box", name)
        box.Length, box.Width, box.Height = size
        members.append(box)
    doc.recompute()
    for m in members:
        m.ViewObject.ShapeColor = COLOURS[m.Label]
    FreeCADGui.Selection.clearSelection()
    for m in members:
        FreeCADGui.Selection.addSelection(m)
    FreeCADGui.runCommand("CoordAsm_Create")
    wait_until(lambda: FreeCADGui.Control.activeDialog(), "the create task panel", 60)
    mw = FreeCADGui.getMainWindow()
    tables = [w for w in mw.findChildren(QtWidgets.QTableWidget) if w.isVisible()]
    if not tables or tables[0].rowCount() != 2:
        raise AssertionError(
            f"the panel should show one row per member (2), has {tables[0].rowCount() if tables else 'no table'}"
        )
    log("joint panel open with 2 rows")
    ok = [b.button(QtWidgets.QDialogButtonBox.Ok) for b in mw.findChildren(QtWidgets.QDialogButtonBox)]
    next(b for b in ok if b is not None and b.isVisible() and b.isEnabled()).click()
    wait_until(
        lambda: [o for o in doc.Objects if o.TypeId == "Part::FeaturePython"] and not FreeCADGui.Control.activeDialog(),
        "the joint to be created",
        TIMEOUT_S,
    )
    asm = [o for o in doc.Objects if o.TypeId == "Part::FeaturePython"][0]
    log(f"{asm.Label}: {asm.Status}")
    if not asm.Valid:
        raise AssertionError(f"the joint is not valid: {asm.Status}")
    from coordasm_wb.objects.assembly import parts_of

    for part, member in zip(parts_of(asm), members):
        got = tuple(round(c, 2) for c in part.ViewObject.ShapeColor[:3])
        if got != COLOURS[member.Label] or not part.Label.endswith(member.Label):
            raise AssertionError(
                f"part {part.Label} has colour {got}; member {member.Label} has {COLOURS[member.Label]}"
            )
        if member.ViewObject.Visibility or doc.getObject(member.Name) is None:
            raise AssertionError(f"member {member.Label} should be hidden and kept")
    log("parts keep the members' labels and colours; members hidden")


def start():
    try:
        run()
    except Exception as exc:
        traceback.print_exc()
        finish(False, f"{type(exc).__name__}: {exc}")
    finish(True)


QtCore.QTimer.singleShot(500, start)
QtCore.QTimer.singleShot(int(1000 * (TIMEOUT_S + 60)), lambda: finish(False, "global timeout"))
