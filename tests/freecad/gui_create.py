"""GUI test (run inside FreeCAD under Xvfb, not by pytest directly):

    xvfb-run -a -s "-screen 0 1600x1000x24" freecad tests/freecad/gui_create.py

Activates the CoordAsm workbench, selects a solid, runs the Create command, presses OK in its task panel,
waits for the recompute, runs Verify (contact colours) and saves screenshots.  Results go to the folder in
COORDASM_GUI_OUT (default: a temp folder): gui_result.json and *.png.  Exit status 0 only if every step
passed; FreeCAD is left with os._exit so no dialog can hang the run.
"""

import json
import os
import sys
import tempfile
import time
import traceback

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui  # FreeCAD's shim: its QtGui holds the widgets too

QtWidgets = QtGui

OUT = os.environ.get("COORDASM_GUI_OUT") or tempfile.mkdtemp(prefix="coordasm_gui_")
RESULT = {"steps": [], "ok": False, "out": OUT}
TIMEOUT_S = float(os.environ.get("COORDASM_GUI_TIMEOUT", "150"))
_t0 = time.time()


def log(msg):
    RESULT["steps"].append(msg)
    sys.stdout.write(f"GUITEST {time.time() - _t0:6.1f}s {msg}\n")
    sys.stdout.flush()


def finish(ok, error=None):
    RESULT["ok"] = bool(ok)
    if error:
        RESULT["error"] = error
    with open(os.path.join(OUT, "gui_result.json"), "w") as fh:
        json.dump(RESULT, fh, indent=2)
    sys.stdout.write(f"GUITEST {'PASSED' if ok else 'FAILED'} {error or ''}\n")
    sys.stdout.flush()
    os._exit(0 if ok else 1)


def image_stats(path):
    """(fraction of non-background pixels, number of distinct colours) of a PNG (sampled)."""
    img = QtGui.QImage(path)
    if img.isNull():
        return 0.0, 0
    w, h = img.width(), img.height()
    bg = img.pixel(0, 0)
    non_bg, colours, n = 0, set(), 0
    for y in range(0, h, 4):
        for x in range(0, w, 4):
            p = img.pixel(x, y)
            n += 1
            colours.add(p & 0xF0F0F0)
            if p != bg:
                non_bg += 1
    return non_bg / max(n, 1), len(colours)


def screenshot(name, require_colours=3):
    view = FreeCADGui.ActiveDocument.ActiveView
    FreeCADGui.updateGui()
    path = os.path.join(OUT, name)
    view.saveImage(path, 1200, 900, "White")
    frac, colours = image_stats(path)
    RESULT.setdefault("screenshots", {})[name] = {"path": path, "non_background": frac, "colours": colours}
    log(f"screenshot {path}: {100 * frac:.1f} % non-background, {colours} colour bins")
    if frac < 0.05 or colours < require_colours:
        raise AssertionError(f"{name} looks blank ({100 * frac:.1f} % drawn, {colours} colours)")


def wait_until(cond, what, seconds=120.0):
    end = time.time() + seconds
    while time.time() < end:
        QtWidgets.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 100)
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def press_ok_in_task_panel():
    """Click the OK button of the open task dialog, as a user would."""
    mw = FreeCADGui.getMainWindow()
    for box in mw.findChildren(QtWidgets.QDialogButtonBox):
        ok = box.button(QtWidgets.QDialogButtonBox.Ok)
        if ok is not None and ok.isVisible() and ok.isEnabled():
            ok.click()
            return
    raise AssertionError("no OK button in the task panel")


def task_widgets(cls):
    """Widgets of type `cls` in the open task panel (the combo view's task box)."""
    mw = FreeCADGui.getMainWindow()
    return [w for w in mw.findChildren(cls) if w.isVisible() and w.window() is mw]


def run():

    FreeCADGui.activateWorkbench("CoordAsmWorkbench")
    wb = FreeCADGui.activeWorkbench()
    log(f"workbench {wb.name() if hasattr(wb, 'name') else type(wb).__name__} active")
    cmds = FreeCADGui.listCommands()
    missing = [
        c
        for c in (
            "CoordAsm_Create",
            "CoordAsm_Verify",
            "CoordAsm_Animate",
            "CoordAsm_ExportSTEP",
            "CoordAsm_ExportIGES",
            "CoordAsm_ExportSTL",
        )
        if c not in cmds
    ]
    if missing:
        raise AssertionError(f"commands not registered: {missing}")
    doc = FreeCAD.newDocument("GuiTest")
    base = doc.addObject("Part::Sphere", "Ball")
    base.Radius = 40
    doc.recompute()
    FreeCADGui.SendMsgToActiveView("ViewFit")
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(base)
    FreeCADGui.runCommand("CoordAsm_Create")
    wait_until(lambda: FreeCADGui.Control.activeDialog(), "the create task panel")
    log("create task panel open")
    combos = [c for c in task_widgets(QtWidgets.QComboBox) if c.findText("Planar 3") >= 0]
    if not combos:
        raise AssertionError("no preset box in the create panel")
    combos[0].setCurrentText("Planar 3")  # K = 3: a 2 s design keeps the test short
    tables = task_widgets(QtWidgets.QTableWidget)
    if not tables or tables[0].rowCount() != 3:
        raise AssertionError(
            f"the direction table should show 3 rows for Planar 3, has {tables[0].rowCount() if tables else 'no table'}"
        )
    check_stays_put_box(tables[0], combos[0])
    press_ok_in_task_panel()
    wait_until(
        lambda: [o for o in doc.Objects if o.TypeId == "Part::FeaturePython"] and not FreeCADGui.Control.activeDialog(),
        "the assembly to be created",
        TIMEOUT_S,
    )
    asm = [o for o in doc.Objects if o.TypeId == "Part::FeaturePython"][0]
    log(f"assembly {asm.Label}: {asm.Status}; {len(asm.Group)} parts")
    RESULT["status"] = asm.Status
    if "Invalid" in asm.State or not asm.Group:
        raise AssertionError(f"the create command gave no parts: {asm.Status}")
    if base.ViewObject.Visibility:
        raise AssertionError("the base solid should be hidden after creation")
    # "From selection" in the create panel: a face gives its normal, an edge its direction
    from coordasm_wb.taskpanels.task_create import direction_from_selection

    probe = doc.addObject("Part::Box", "Probe")
    probe.Placement.Base = FreeCAD.Vector(100, 0, 0)
    probe.recompute()
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(doc.Name, probe.Name, "Face6")
    n = direction_from_selection()
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(doc.Name, probe.Name, "Edge1")
    e = direction_from_selection()
    log(f"direction from Face6: {tuple(round(c, 6) for c in n)}, from Edge1: {tuple(round(c, 6) for c in e)}")
    if (n - FreeCAD.Vector(0, 0, 1)).Length > 1e-9 or abs(abs(e.z) - 1) > 1e-9:
        raise AssertionError(f"wrong direction from selection: face {n}, edge {e}")
    FreeCADGui.Selection.clearSelection()
    doc.removeObject(probe.Name)
    view = FreeCADGui.activeDocument().activeView()
    view.setCameraOrientation(FreeCAD.Rotation(FreeCAD.Vector(1, 0, 0), 55))  # looking down on the cut plane
    FreeCADGui.SendMsgToActiveView("ViewFit")
    screenshot("create.png", require_colours=len(asm.Group))
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(asm)
    FreeCADGui.runCommand("CoordAsm_Verify")
    wait_until(lambda: FreeCADGui.Control.activeDialog(), "the verify task panel")
    diffuse = {o.Name: len(set(o.ViewObject.DiffuseColor)) for o in asm.Group}
    log(f"verify panel open; distinct face colours per part {diffuse}")
    if not all(n >= 2 for n in diffuse.values()):
        raise AssertionError(f"verify should colour contact faces on every part: {diffuse}")
    import coordasm_wb
    from core.colours import CONTACT_COLOURS, NO_CONTACT

    # the workbench paints each class in core.colours' colour, the one core's pictures use
    classes = coordasm_wb.verify([asm], color=False)["face_classes"]
    for o in asm.Group:
        for f, (cls, got) in enumerate(zip(classes[o.Name], o.ViewObject.DiffuseColor)):
            want = NO_CONTACT if cls == "none" else CONTACT_COLOURS[cls]
            if max(abs(a - b) for a, b in zip(got[:3], want)) > 1.5 / 255:
                raise AssertionError(f"{o.Label} face {f + 1} ({cls}): colour {got[:3]}, expected {want}")
    log("verify colours match core.colours for every face")

    coordasm_wb.explode(asm, 0.35)  # apart, so the coloured contact faces are visible
    FreeCADGui.SendMsgToActiveView("ViewFit")
    screenshot("verify.png")
    coordasm_wb.explode(asm, 0.0)
    close = [
        b
        for box in task_widgets(QtWidgets.QDialogButtonBox)
        for b in [box.button(QtWidgets.QDialogButtonBox.Close)]
        if b is not None
    ]
    if not close:
        raise AssertionError("no Close button in the verify panel")
    close[0].click()  # restores the part colours
    wait_until(lambda: not FreeCADGui.Control.activeDialog(), "the verify panel to close")
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(asm)
    FreeCADGui.runCommand("CoordAsm_Animate")
    wait_until(lambda: FreeCADGui.Control.activeDialog(), "the animate task panel")
    sliders = task_widgets(QtWidgets.QSlider)
    if not sliders:
        raise AssertionError("no slider in the animate panel")
    rest = [k.Placement.Base for k in asm.Group]
    sliders[0].setValue(sliders[0].maximum() // 2)  # as if the user dragged it half way
    moved = [(k.Placement.Base - r).Length for k, r in zip(asm.Group, rest)]
    log(f"slider at half: parts moved {[round(m, 1) for m in moved]} mm")
    if not all(m > 1.0 for m in moved):
        raise AssertionError(f"the slider did not move every part: {moved}")
    FreeCADGui.SendMsgToActiveView("ViewFit")
    screenshot("animate.png")
    play = [b for b in task_widgets(QtWidgets.QPushButton) if b.text() == "Play"]
    if not play:
        raise AssertionError("no Play button in the animate panel")
    start_value = sliders[0].value()
    play[0].click()
    wait_until(lambda: sliders[0].value() != start_value, "Play to move the slider", 10)
    play[0].click()  # pause
    log(f"Play moved the slider from {start_value} to {sliders[0].value()}")
    for box in task_widgets(QtWidgets.QDialogButtonBox):
        b = box.button(QtWidgets.QDialogButtonBox.Close)
        if b is not None:
            b.click()
    wait_until(lambda: not FreeCADGui.Control.activeDialog(), "the animate panel to close")
    back = [(k.Placement.Base - r).Length for k, r in zip(asm.Group, rest)]
    if max(back) > 1e-9:
        raise AssertionError(f"closing the animation should put the parts back: {back}")
    asm.ViewObject.Visibility = False  # hiding the assembly hides its parts; a part can be hidden alone
    hidden = [k.ViewObject.Visibility for k in asm.Group]
    asm.ViewObject.Visibility = True
    asm.Group[0].ViewObject.Visibility = False
    alone = [k.ViewObject.Visibility for k in asm.Group]
    asm.Group[0].ViewObject.Visibility = True
    if any(hidden) or alone != [False] + [True] * (len(alone) - 1):
        raise AssertionError(f"visibility: assembly hidden -> {hidden}, one part hidden -> {alone}")
    log("visibility: the assembly hides its parts, a part hides alone")
    check_gui_step_export(asm)
    check_preference_page()
    check_edit_and_delete(doc, asm, base)
    check_stays_put_round_trip()
    check_headless_file()
    finish(True)


def check_stays_put_box(table, preset_box):
    """Ticking "stays put" zeroes that row and locks its numbers; choosing the preset again restores it."""
    held = table.item(2, 3)
    if held is None or table.horizontalHeaderItem(3).text() != "stays put":
        raise AssertionError("the direction table has no 'stays put' column")
    if held.checkState() != QtCore.Qt.Unchecked:
        raise AssertionError("a preset row should not start as held")
    held.setCheckState(QtCore.Qt.Checked)
    cells = [table.item(2, c) for c in range(3)]
    if [c.text() for c in cells] != ["0"] * 3 or any(c.flags() & QtCore.Qt.ItemIsEditable for c in cells):
        raise AssertionError(f"a held row should read 0, 0, 0 and be locked: {[c.text() for c in cells]}")
    if preset_box.currentText() != "Custom":
        raise AssertionError("holding a part should switch the preset to Custom")
    preset_box.setCurrentText("Planar 3")
    if table.item(2, 3).checkState() != QtCore.Qt.Unchecked or table.item(2, 0).text() == "0":
        raise AssertionError("choosing Planar 3 again should give back its three moving directions")
    log("'stays put' zeroes and locks a row; the preset restores it")


def check_stays_put_round_trip():
    """A ticked "stays put" row reaches the object's Directions as (0, 0, 0), and the edit panel shows it
    ticked and locked again (panels built off-screen, object not recomputed: no design runs)."""
    from coordasm_wb.make.make_assembly import make_assembly
    from coordasm_wb.taskpanels.task_create import STAYS, TaskCreate

    doc = FreeCAD.newDocument("StaysPut")
    try:
        box = doc.addObject("Part::Box", "Drawer")
        doc.recompute()
        panel = TaskCreate(base=box)
        panel.preset.setCurrentText("Planar 3")
        panel.table.item(2, STAYS).setCheckState(QtCore.Qt.Checked)
        asm = make_assembly(box, panel.directions(), recompute=False)
        got = [[v.x, v.y, v.z] for v in asm.Directions]
        if got[2] != [0.0, 0.0, 0.0] or not all(any(v) for v in got[:2]):
            raise AssertionError(f"the held row should reach the object as (0, 0, 0): {got}")
        edit = TaskCreate(obj=asm)
        ticked = [edit.table.item(r, STAYS).checkState() == QtCore.Qt.Checked for r in range(edit.table.rowCount())]
        if ticked != [False, False, True] or edit.table.item(2, 0).flags() & QtCore.Qt.ItemIsEditable:
            raise AssertionError(f"the edit panel should show only row 3 held and locked: {ticked}")
    finally:
        FreeCAD.closeDocument(doc.Name)
    log("'stays put' round-trips: panel -> Directions (0, 0, 0) -> edit panel ticked")


def check_edit_and_delete(doc, asm, base):
    """Double-click opens the edit panel with the feature's values; deleting removes the generated parts."""
    FreeCADGui.ActiveDocument.setEdit(asm.Name, 0)
    wait_until(lambda: FreeCADGui.Control.activeDialog(), "the edit panel")
    tables = task_widgets(QtWidgets.QTableWidget)
    if not tables or tables[0].rowCount() != len(asm.Directions):
        raise AssertionError("the edit panel should list the feature's directions")
    for box in task_widgets(QtWidgets.QDialogButtonBox):
        b = box.button(QtWidgets.QDialogButtonBox.Cancel)
        if b is not None:
            b.click()
    wait_until(lambda: not FreeCADGui.Control.activeDialog(), "the edit panel to close")
    log("edit panel opened with the feature's directions and cancelled")
    kids = [k.Name for k in asm.Group]
    name = asm.Name
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(asm)
    FreeCADGui.runCommand("Std_Delete")
    FreeCADGui.updateGui()
    left = [n for n in kids + [name] if doc.getObject(n) is not None]
    if left:
        raise AssertionError(f"deleting the assembly left {left}")
    if not base.ViewObject.Visibility:
        raise AssertionError("deleting the assembly should show its base again")
    log("delete removed the assembly and its parts and showed the base")


def check_gui_step_export(asm):
    """With the GUI up, STEP goes through ImportGui: part names and view colours survive a round trip."""
    import ImportGui

    import coordasm_wb

    path = coordasm_wb.export_step(asm, os.path.join(OUT, "gui_export.step"))
    doc2 = FreeCAD.newDocument("StepBack")
    ImportGui.insert(path, doc2.Name, merge=False)
    solids = {o.Label: o for o in doc2.Objects if o.isDerivedFrom("Part::Feature") and len(o.Shape.Solids) == 1}
    for k in asm.Group:
        if k.Label not in solids:
            raise AssertionError(f"part {k.Label} missing after STEP round trip: {sorted(solids)}")
        got = tuple(round(c, 2) for c in solids[k.Label].ViewObject.ShapeColor[:3])
        want = tuple(round(c, 2) for c in k.ViewObject.ShapeColor[:3])
        if got != want:
            raise AssertionError(f"{k.Label}: colour {got} after STEP round trip, expected {want}")
    FreeCAD.closeDocument(doc2.Name)
    FreeCAD.setActiveDocument(asm.Document.Name)
    FreeCADGui.ActiveDocument = FreeCADGui.getDocument(asm.Document.Name)
    log(f"STEP via ImportGui: {len(asm.Group)} parts came back with names and colours")


def check_preference_page():
    from coordasm_wb import resources

    page = FreeCADGui.PySideUic.loadUi(resources.ui("preferences"))
    names = {w.objectName() for w in page.findChildren(QtWidgets.QWidget)}
    missing = {"VenvPath", "DefaultMaxFaces", "AnimationSeconds", "ExplodeFactor"} - names
    if missing:
        raise AssertionError(f"preference page lacks {missing}")
    log("preference page loads with VenvPath, DefaultMaxFaces, AnimationSeconds, ExplodeFactor")


def check_headless_file():
    """A file saved by freecadcmd (no GUI data) opens with our view provider and the part colours."""
    path = os.environ.get("COORDASM_HEADLESS_FILE")
    if not path:
        log("no COORDASM_HEADLESS_FILE given: headless-file check skipped")
        return
    from coordasm_wb.viewproviders.view_assembly import ViewProviderAssembly

    doc = FreeCAD.openDocument(path)
    asm = [o for o in doc.Objects if o.TypeId == "Part::FeaturePython"][0]
    if not isinstance(asm.ViewObject.Proxy, ViewProviderAssembly):
        raise AssertionError(f"view provider not re-attached: {asm.ViewObject.Proxy!r}")
    if asm.ViewObject.DisplayMode != "Assembly":
        raise AssertionError(f"the assembly itself should draw nothing, display mode {asm.ViewObject.DisplayMode}")
    for k in asm.Group:
        want = tuple(round(c, 2) for c in k.CoordAsmColor[:3])
        got = tuple(round(c, 2) for c in k.ViewObject.ShapeColor[:3])
        if want != got:
            raise AssertionError(f"{k.Label}: colour {got} instead of {want}")
    log(
        f"headless file: active {FreeCADGui.ActiveDocument.Document.Name}, visibility "
        f"{[(o.Name, o.ViewObject.Visibility) for o in doc.Objects]}"
    )
    FreeCADGui.updateGui()
    FreeCADGui.SendMsgToActiveView("ViewFit")
    screenshot("headless_file.png")
    log(f"headless file {os.path.basename(path)} opened with {len(asm.Group)} coloured parts")


def start():
    try:
        run()
    except Exception as exc:
        traceback.print_exc()
        finish(False, f"{type(exc).__name__}: {exc}")


QtCore.QTimer.singleShot(500, start)
QtCore.QTimer.singleShot(int(1000 * (TIMEOUT_S + 60)), lambda: finish(False, "global timeout"))
