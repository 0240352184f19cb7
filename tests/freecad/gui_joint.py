"""GUI test of joints from members (run inside FreeCAD under Xvfb, not by pytest directly):

    xvfb-run -a -s "-screen 0 1600x1000x24" freecad tests/freecad/gui_joint.py

Two coloured beams that meet in an L are selected, Create opens the panel with one row per member, OK designs
it: each part keeps its member's colour (ShapeColor) and label, the members are hidden, not deleted.  Then the
panel's fabrication fields reach a joint (cnc3 with a tool too large for the beams: the feature is marked with
the reason), and members that do not meet get a one-line message instead of a traceback.  The panel fits
FreeCAD's default combo-view width (panel.png); a mesh among the selected objects gets a one-line message.  The result goes to
COORDASM_GUI_OUT/gui_joint_result.json; exit 0 only if every check passed.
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
    open_panel_on(members)
    mw = FreeCADGui.getMainWindow()
    tables = [w for w in mw.findChildren(QtWidgets.QTableWidget) if w.isVisible()]
    if not tables or tables[0].rowCount() != 2:
        raise AssertionError(
            f"the panel should show one row per member (2), has {tables[0].rowCount() if tables else 'no table'}"
        )
    count = next(w for w in mw.findChildren(QtWidgets.QSpinBox) if w.toolTip() == "Number of parts for 'Spread n'")
    if count.value() != 2:  # it said 5 beside the two member rows
        raise AssertionError(f"the panel's part count should be the member count 2, is {count.value()}")
    log("joint panel open with 2 rows")
    check_panel_fits()
    press_ok()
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
    check_cnc3_from_panel(doc, members)
    check_members_that_do_not_meet(doc, members[0])
    check_mixed_selection(doc, members[0])


def open_panel_on(objects):
    FreeCADGui.Selection.clearSelection()
    for o in objects:
        FreeCADGui.Selection.addSelection(o)
    FreeCADGui.runCommand("CoordAsm_Create")
    wait_until(lambda: FreeCADGui.Control.activeDialog(), "the create task panel", 60)


def press_ok():
    mw = FreeCADGui.getMainWindow()
    ok = [b.button(QtWidgets.QDialogButtonBox.Ok) for b in mw.findChildren(QtWidgets.QDialogButtonBox)]
    next(b for b in ok if b is not None and b.isVisible() and b.isEnabled()).click()


def panel_field(label):
    """The visible task-panel widget in the form row labelled `label`."""
    for lay in FreeCADGui.getMainWindow().findChildren(QtWidgets.QFormLayout):
        for row in range(lay.rowCount()):
            name = lay.itemAt(row, QtWidgets.QFormLayout.LabelRole)
            field = lay.itemAt(row, QtWidgets.QFormLayout.FieldRole)
            if name and field and name.widget() and name.widget().text() == label and field.widget().isVisible():
                return field.widget()
    raise AssertionError(f"no visible field {label!r} in the task panel")


def check_cnc3_from_panel(doc, members):
    """cnc3 and a 40 mm tool picked in the panel reach the joint: 2R is more than the 60 mm beams' section, so
    the feature is marked at once with that reason (nothing designed) and the members stay."""
    old = {o.Name for o in doc.Objects if o.TypeId == "Part::FeaturePython"}

    def new_joints():
        return {o.Name for o in doc.Objects if o.TypeId == "Part::FeaturePython"} - old

    open_panel_on(members)
    panel_field("Process").setCurrentText("cnc3")
    panel_field("Tool radius").setValue(40.0)
    panel_field("Min thickness").setValue(5.0)
    panel_field("Allow thin").setChecked(True)
    press_ok()
    wait_until(lambda: new_joints() and not FreeCADGui.Control.activeDialog(), "the cnc3 joint to be created", 60)
    (name,) = new_joints()
    asm = doc.getObject(name)
    if (asm.Process, asm.ToolRadius.Value) != ("cnc3", 40.0):
        raise AssertionError(f"the panel's process did not reach the joint: {asm.Process}, {asm.ToolRadius}")
    if (asm.MinThickness.Value, asm.AllowThin) != (5.0, True):
        raise AssertionError(f"the panel's thin fields did not reach the joint: {asm.MinThickness}, {asm.AllowThin}")
    want = "Failed: ToolRadius 40 mm is too large for member 1 (Rail)"
    if "Invalid" not in asm.State or not asm.Status.startswith(want) or "\n" in asm.Status:
        raise AssertionError(f"the joint should be marked with {want!r}: {asm.State}, {asm.Status!r}")
    if any(doc.getObject(m.Name) is None for m in members):
        raise AssertionError("a failed joint must keep its members")
    log(f"cnc3 from the panel reaches the joint: {asm.Status}")


def check_panel_fits():
    """At FreeCAD's default combo-view width every button, field and the direction table's "stays put" column
    of the panel lie inside the task view (they were cut off at its right edge); screenshot panel.png."""
    mw = FreeCADGui.getMainWindow()
    table = next(w for w in mw.findChildren(QtWidgets.QTableWidget) if w.isVisible())
    view = table.parentWidget()
    while view is not None and not isinstance(view, QtWidgets.QScrollArea):
        view = view.parentWidget()
    if view is None:
        raise AssertionError("the create panel is not inside FreeCAD's task view")
    port = view.viewport()
    wait_until(lambda: port.width() > 0, "the task view to be laid out", 10)
    mw.grab().save(os.path.join(OUT, "panel.png"))
    panel = view.widget()
    widgets = [table, *panel.findChildren(QtWidgets.QAbstractButton), *panel.findChildren(QtWidgets.QAbstractSpinBox)]
    cut = []
    for w in widgets:
        if w.isVisible():
            right = w.mapTo(port, QtCore.QPoint(w.width(), 0)).x()
            if right > port.width():
                cut.append(f"{type(w).__name__} {getattr(w, 'text', lambda: '')()!r} ends at {right} px")
    header = table.horizontalHeader()
    stays = header.sectionViewportPosition(3) + header.sectionSize(3)
    if stays > table.viewport().width():
        cut.append(f"the 'stays put' column ends at {stays} px of {table.viewport().width()}")
    if cut:
        raise AssertionError(f"the task view is {port.width()} px wide; cut off: {'; '.join(cut)}")
    log(f"the panel fits the {port.width()} px task view ({len(widgets)} widgets checked)")


def message_box_on_create(objects):
    """The text of the message box Create shows on these selected objects (AssertionError if a panel opens)."""
    seen = []

    def close_message_box():
        box = QtWidgets.QApplication.activeModalWidget()
        if isinstance(box, QtWidgets.QMessageBox):
            seen.append(box.text())
            box.accept()
        elif not seen:
            QtCore.QTimer.singleShot(200, close_message_box)

    QtCore.QTimer.singleShot(200, close_message_box)
    FreeCADGui.Selection.clearSelection()
    for o in objects:
        FreeCADGui.Selection.addSelection(o)
    FreeCADGui.runCommand("CoordAsm_Create")  # the message box's own event loop runs the timer
    wait_until(lambda: seen, "a message box", 30)
    if FreeCADGui.Control.activeDialog():
        raise AssertionError(f"a panel opened besides the message {seen[0]!r}")
    return seen[0]


def check_members_that_do_not_meet(doc, member):
    """Create on solids that do not meet: a message box with core's one line, no panel."""
    far = doc.addObject("Part::Box", "Far")
    far.Placement.Base = FreeCAD.Vector(1000, 0, 0)
    doc.recompute()
    text = message_box_on_create([member, far])
    if "does not touch the others" not in text or "\n" in text:
        raise AssertionError(f"members that do not meet: expected one line and no panel, got {text!r}")
    log(f"members that do not meet: {text}")


def check_mixed_selection(doc, member):
    """A solid and a mesh selected: one line naming the mesh, why and how to fix it, no panel (Create made a
    single-solid assembly of the first object); nothing is added to the document.  The same for an edge."""
    import Mesh

    mesh = doc.addObject("Mesh::Feature", "Scan")
    mesh.Mesh = Mesh.createBox(40, 40, 40)
    doc.recompute()
    names = sorted(o.Name for o in doc.Objects)
    text = message_box_on_create([member, mesh])
    want = "Scan is a mesh, not a solid: a joint takes 2-6 solids; convert it"
    if not text.startswith(want) or "\n" in text or sorted(o.Name for o in doc.Objects) != names:
        raise AssertionError(f"a mesh among the members: expected {want!r}..., no new object; got {text!r}")
    log(f"a mesh among the members: {text}")
    circle = doc.addObject("Part::Circle", "Ring")  # an edge: a shape without a solid
    doc.recompute()
    text = message_box_on_create([member, circle])
    if not text.startswith("Ring is not a solid (its shape type is Edge): a joint takes 2-6 solids") or "\n" in text:
        raise AssertionError(f"an edge among the members: expected one line naming Ring, got {text!r}")
    log(f"an edge among the members: {text}")


def start():
    try:
        run()
    except Exception as exc:
        traceback.print_exc()
        finish(False, f"{type(exc).__name__}: {exc}")
    finish(True)


QtCore.QTimer.singleShot(500, start)
QtCore.QTimer.singleShot(int(1000 * (TIMEOUT_S + 60)), lambda: finish(False, "global timeout"))
