"""Task panel to create (base given) or edit (obj given) a coordinate-motion assembly.

Presets, an editable direction table (one row per part, with a "stays put" box that holds that part: its
direction becomes (0, 0, 0)), "from selection" to take a direction from a selected edge (its direction) or
face (its normal), the options, and the protected faces.  OK applies
everything in one undo step and recomputes; Cancel changes nothing.
"""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui as QtWidgets  # FreeCAD's shim: its QtGui holds the widgets too

from coordasm_wb import bridge, env, preferences, presets
from coordasm_wb.taskpanels.process_fields import ProcessFields
from coordasm_wb.taskpanels.thin_fields import ThinFields

STAYS = 3  # table column of the "stays put" check box


def direction_from_selection() -> "FreeCAD.Vector":
    """The direction of the selected straight edge, or the normal of the selected face (at its centre)."""
    for s in FreeCADGui.Selection.getSelectionEx():
        for sub in s.SubObjects:
            if sub.ShapeType == "Edge":
                if not sub.Curve.TypeId.endswith("Line") and "Line" not in type(sub.Curve).__name__:
                    a, b = sub.ParameterRange
                    d = sub.tangentAt(0.5 * (a + b))
                else:
                    d = sub.Vertexes[-1].Point - sub.Vertexes[0].Point
                if d.Length > 0:
                    return d.normalize()
            if sub.ShapeType == "Face":
                u0, u1, v0, v1 = sub.ParameterRange
                n = sub.normalAt(0.5 * (u0 + u1), 0.5 * (v0 + v1))
                if n.Length > 0:
                    return n.normalize()
    raise ValueError("select an edge (its direction is used) or a face (its normal is used) in the 3D view")


class TaskCreate:
    def __init__(self, base=None, obj=None, protected=None, members=None):
        if base is None and obj is None and not members:
            raise ValueError("TaskCreate needs a base object, members or an assembly to edit")
        self.obj = obj
        self.members = list(obj.Members) if obj is not None else list(members or [])  # a joint's members
        self.base = obj.Base if obj is not None else base
        self.protected = list(obj.Protected) if obj is not None else list(protected or [])
        self.form = self._build()
        self._load()

    # ------------------------------------------------------------------ widgets
    def _build(self) -> QtWidgets.QWidget:
        w = QtWidgets.QWidget()
        w.setWindowTitle("Coordinate-motion assembly" if self.obj is None else f"Edit {self.obj.Label}")
        lay = QtWidgets.QVBoxLayout(w)
        what = (
            f"Members: <b>{', '.join(m.Label for m in self.members)}</b>"
            if self.members
            else f"Base: <b>{self.base.Label if self.base else '(none)'}</b>"
        )
        lay.addWidget(QtWidgets.QLabel(what))

        box = QtWidgets.QGroupBox("Directions (one per part)")
        g = QtWidgets.QGridLayout(box)
        self.preset = QtWidgets.QComboBox()
        self.preset.addItems(presets.PRESETS)
        self.preset.setSizeAdjustPolicy(QtWidgets.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.preset.setMinimumContentsLength(8)  # FreeCAD's default dock is narrower than "Tetrahedral 4" + the rest
        self.count = QtWidgets.QSpinBox()
        self.count.setRange(2, 30)
        self.count.setToolTip("Number of parts for 'Spread n'")
        g.addWidget(QtWidgets.QLabel("Preset"), 0, 0)
        g.addWidget(self.preset, 0, 1)
        g.addWidget(self.count, 0, 2)
        self.table = QtWidgets.QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(["x", "y", "z", "stays put"])
        self.table.horizontalHeaderItem(STAYS).setToolTip(
            "Hold this part: it does not move (direction 0, 0, 0); the other parts leave it"
        )
        header = self.table.horizontalHeader()  # x, y, z share what the check box column leaves
        header.setMinimumSectionSize(36)
        header.setSectionResizeMode(QtWidgets.QHeaderView.Stretch)
        header.setSectionResizeMode(STAYS, QtWidgets.QHeaderView.ResizeToContents)
        self.table.setMinimumHeight(140)
        g.addWidget(self.table, 1, 0, 1, 3)
        self.add_btn = QtWidgets.QPushButton("Add")
        self.del_btn = QtWidgets.QPushButton("Remove")
        self.pick_btn = QtWidgets.QPushButton("From selection")
        self.pick_btn.setToolTip(
            "Selected edge: its direction; selected face: its normal. Replaces the current "
            "row, or adds one when no row is selected"
        )
        rows = QtWidgets.QHBoxLayout()  # not in the grid's columns: they would widen the preset's
        rows.addWidget(self.add_btn)
        rows.addWidget(self.del_btn)
        g.addLayout(rows, 2, 0, 1, 3)
        g.addWidget(self.pick_btn, 3, 0, 1, 3)  # its own row: three buttons side by side overflow the dock
        lay.addWidget(box)

        opt = QtWidgets.QGroupBox("Options")
        f = QtWidgets.QFormLayout(opt)
        f.setRowWrapPolicy(QtWidgets.QFormLayout.DontWrapRows)  # short labels and fields fit the default dock
        self.teeth = QtWidgets.QSpinBox()
        bounds = env.require_stage("core.api_args", "design options")  # the one set of bounds
        self.teeth.setRange(bounds.TEETH_PER_PAIR_MIN, bounds.TEETH_PER_PAIR_MAX)
        self.seed = QtWidgets.QSpinBox()
        self.seed.setRange(0, 1_000_000)
        self.clearance = QtWidgets.QDoubleSpinBox()
        self.clearance.setRange(0.0, 100.0)
        self.clearance.setDecimals(3)
        self.clearance.setSuffix(" mm")
        self.fillet = QtWidgets.QDoubleSpinBox()
        self.fillet.setRange(0.0, 100.0)
        self.fillet.setDecimals(3)
        self.fillet.setSuffix(" mm")
        self.teeth.setToolTip("M: most teeth per pair of neighbouring parts")
        f.addRow("Teeth per pair", self.teeth)
        f.addRow("Seed", self.seed)
        f.addRow("Clearance", self.clearance)
        f.addRow("Fillet radius", self.fillet)
        self.fab = ProcessFields(f)
        self.thin = ThinFields(f)
        self.protect_label = QtWidgets.QLabel()
        self.protect_btn = QtWidgets.QPushButton("Use selected faces")
        self.protect_btn.setToolTip("Faces of the base that the cuts should stay away from")
        f.addRow(self.protect_label)
        f.addRow(self.protect_btn)
        lay.addWidget(opt)
        self.status = QtWidgets.QLabel()
        self.status.setWordWrap(True)
        lay.addWidget(self.status)

        self.preset.currentTextChanged.connect(self._preset_changed)
        self.count.valueChanged.connect(lambda _v: self._preset_changed(self.preset.currentText()))
        self.add_btn.clicked.connect(lambda: self._append_row((0.0, 0.0, 1.0)))
        self.del_btn.clicked.connect(self._remove_row)
        self.pick_btn.clicked.connect(self._pick)
        self.protect_btn.clicked.connect(self._take_protected)
        self.table.itemChanged.connect(self._table_edited)
        return w

    def _load(self) -> None:
        o = self.obj
        self._loading = True
        if o is not None:
            self.preset.setCurrentText(o.Preset)
            self.count.setValue(max(2, o.PartCount))
            self._fill_table(bridge.triples(o.Directions))
            self.teeth.setValue(o.TeethPerPair)
            self.seed.setValue(o.Seed)
            self.clearance.setValue(o.Clearance.Value)
            self.fillet.setValue(o.Fillet.Value)
            self.fab.load(o)
            self.thin.load(o)
            self.status.setText(o.Status)
        else:
            name = str(preferences.get("DefaultPreset"))
            self.preset.setCurrentText(name if name in presets.PRESETS else "Tetrahedral 4")
            self.count.setValue(5)
            self.teeth.setValue(int(preferences.get("DefaultMaxFaces")))
            self.seed.setValue(int(preferences.get("DefaultSeed")))
            if self.members:  # one row per member: its axis, pointing away from the others
                from coordasm_wb.make.make_joint import default_directions

                self.preset.setCurrentText(presets.CUSTOM)
                self.count.setValue(len(self.members))  # one part per member, not the sphere presets' 5
                self._fill_table(default_directions(self.members))
            else:
                self._fill_table(presets.preset_directions(self.preset.currentText(), 5))
        self._loading = False
        self._show_protected()

    # ------------------------------------------------------------------ table
    def _fill_table(self, rows) -> None:
        was = self._loading if hasattr(self, "_loading") else False
        self._loading = True
        self.table.setRowCount(0)
        for r in rows:
            self._append_row(r)
        self._loading = was

    def _append_row(self, v) -> None:
        was = getattr(self, "_loading", False)
        self._loading = True
        row = self.table.rowCount()
        self.table.insertRow(row)
        for c in range(3):
            self.table.setItem(row, c, QtWidgets.QTableWidgetItem(f"{float(v[c]):.6g}"))
        held = QtWidgets.QTableWidgetItem()
        held.setFlags(QtCore.Qt.ItemIsUserCheckable | QtCore.Qt.ItemIsEnabled)
        self.table.setItem(row, STAYS, held)
        self._set_held(row, not any(float(x) for x in v))
        self._loading = was
        if not was:
            self._table_edited()

    def _remove_row(self) -> None:
        row = self.table.currentRow()
        if row >= 0:
            self.table.removeRow(row)
            self._table_edited()

    def _set_held(self, row: int, held: bool) -> None:
        """Tick or clear "stays put": a held row shows (0, 0, 0) and its numbers cannot be edited."""
        was = getattr(self, "_loading", False)
        self._loading = True
        self.table.item(row, STAYS).setCheckState(QtCore.Qt.Checked if held else QtCore.Qt.Unchecked)
        for c in range(3):
            item = self.table.item(row, c)
            if held:
                item.setText("0")
                item.setFlags(item.flags() & ~QtCore.Qt.ItemIsEditable)
            else:
                item.setFlags(item.flags() | QtCore.Qt.ItemIsEditable)
        self._loading = was

    def _table_edited(self, item=None):
        if getattr(self, "_loading", False):
            return
        if item is not None and item.column() == STAYS:
            self._set_held(item.row(), item.checkState() == QtCore.Qt.Checked)
        if self.preset.currentText() != presets.CUSTOM:
            self._loading = True
            self.preset.setCurrentText(presets.CUSTOM)
            self._loading = False

    def _preset_changed(self, name: str) -> None:
        if getattr(self, "_loading", False) or name == presets.CUSTOM:
            return
        self.count.setEnabled(name == "Spread n")
        self._fill_table(presets.preset_directions(name, self.count.value()))

    def directions(self) -> list[list[float]]:
        """The table as triples ((0, 0, 0) for a part that stays put); ValueError naming the bad cell.

        The directions themselves are judged by core's one rule when the design runs."""
        out = []
        for r in range(self.table.rowCount()):
            if self.table.item(r, STAYS).checkState() == QtCore.Qt.Checked:
                out.append([0.0, 0.0, 0.0])
                continue
            row = []
            for c in range(3):
                item = self.table.item(r, c)
                text = item.text().strip() if item else ""
                try:
                    row.append(float(text))
                except ValueError:
                    raise ValueError(f"direction {r + 1}, {'xyz'[c]}: {text!r} is not a number") from None
            out.append(row)
        if len(out) < 2:
            raise ValueError("give at least 2 directions (one per part)")
        return out

    def _pick(self) -> None:
        try:
            d = direction_from_selection()
        except ValueError as exc:
            self.status.setText(str(exc))
            return
        row = self.table.currentRow()
        if row < 0:
            self._append_row((d.x, d.y, d.z))
        else:
            self._set_held(row, False)
            for c, v in enumerate((d.x, d.y, d.z)):
                self.table.item(row, c).setText(f"{v:.6g}")
        self.status.setText(f"direction ({d.x:.3f}, {d.y:.3f}, {d.z:.3f}) taken from the selection")

    # ------------------------------------------------------------------ protected faces
    def _take_protected(self) -> None:
        picked = {}
        for s in FreeCADGui.Selection.getSelectionEx():
            faces = [n for n in s.SubElementNames if n.startswith("Face")]
            if faces:
                picked.setdefault(s.Object, []).extend(faces)
        self.protected = list(picked.items())
        self._show_protected()

    def _show_protected(self) -> None:
        n = sum(len(f) for _, f in self.protected)
        self.protect_label.setText(f"Protected faces: {n}")

    # ------------------------------------------------------------------ task dialog API
    def getStandardButtons(self):
        return int(QtWidgets.QDialogButtonBox.Ok | QtWidgets.QDialogButtonBox.Cancel)

    def accept(self):
        from coordasm_wb.make.make_assembly import make_assembly, recompute_assembly, transaction

        try:
            dirs = self.directions()
        except ValueError as exc:
            self.status.setText(f"<span style='color:#c00'>{exc}</span>")
            return False
        preset = self.preset.currentText()
        QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            if self.obj is None and self.members:
                from coordasm_wb.make.make_joint import make_joint

                self.obj = make_joint(
                    self.members,
                    dirs,
                    teeth_per_pair=self.teeth.value(),
                    seed=self.seed.value(),
                    clearance=self.clearance.value(),
                    fillet=self.fillet.value(),
                    **self.fab.values(),
                    **self.thin.values(),
                )
            elif self.obj is None:
                doc = self.base.Document
                with transaction(doc, "Create coordinate-motion assembly"):
                    self.obj = make_assembly(
                        self.base,
                        dirs,
                        teeth_per_pair=self.teeth.value(),
                        seed=self.seed.value(),
                        clearance=self.clearance.value(),
                        fillet=self.fillet.value(),
                        protected=self.protected,
                        part_count=self.count.value(),
                        recompute=False,
                        **self.fab.values(),
                        **self.thin.values(),
                    )
                    if preset != presets.CUSTOM:
                        self.obj.Proxy._updating = True
                        self.obj.Preset = preset  # the table came from this preset
                        self.obj.Proxy._updating = False
                    recompute_assembly(self.obj)
            else:
                o = self.obj
                with transaction(o.Document, f"Edit {o.Label}"):
                    o.Proxy._updating = True
                    try:
                        o.Preset = preset
                        o.PartCount = self.count.value()
                        o.Directions = bridge.vector_list(dirs)
                    finally:
                        o.Proxy._updating = False
                    o.TeethPerPair = self.teeth.value()
                    o.Seed = self.seed.value()
                    o.Clearance = self.clearance.value()
                    o.Fillet = self.fillet.value()
                    self.fab.apply(o)
                    self.thin.apply(o)
                    o.Protected = self.protected
                    recompute_assembly(o)
        except Exception as exc:
            self.status.setText(f"<span style='color:#c00'>{exc}</span>")
            FreeCAD.Console.PrintError(f"CoordAsm: {exc}\n")
            return False
        finally:
            QtWidgets.QApplication.restoreOverrideCursor()
        self._close()
        return True

    def reject(self):
        self._close()
        return True

    def _close(self):
        FreeCADGui.Control.closeDialog()
        if FreeCADGui.ActiveDocument is not None and FreeCADGui.ActiveDocument.getInEdit() is not None:
            FreeCADGui.ActiveDocument.resetEdit()
