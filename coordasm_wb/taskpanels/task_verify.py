"""Task panel: run the verifier on an assembly or parts, colour the faces, show the report; below it, whether
the assembly holds under its weight (Up and Friction fields, optional colouring of the contacts by force)."""

from __future__ import annotations

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from core.colours import CONTACT_COLOURS


def _hex(rgb) -> str:
    return "#%02x%02x%02x" % tuple(int(255 * c) for c in rgb[:3])


def report_html(r: dict) -> str:
    """The verifier's dict as a short human report."""
    ok = r.get("unique_coordinate_motion")
    verdict = (
        "<b style='color:#1a7f1a'>Unique coordinate motion: yes</b>"
        if ok
        else "<b style='color:#c00'>Unique coordinate motion: no</b>"
    )
    c = r.get("contacts", {})
    lines = [
        verdict,
        f"<p>{r.get('reason', '')}</p>",
        f"Disassembly DOF: {r.get('dof')} &nbsp; deadlock: {r.get('deadlock')} &nbsp; "
        f"coordinate: {r.get('coordinate')} &nbsp; unique: {r.get('unique')}",
    ]
    if r.get("matches_directions") is not None:
        lines.append(f"<br>Motion matches the directions: {r['matches_directions']}")
    lines.append(
        "<p>Contact points: "
        + ", ".join(
            f"<span style='color:{_hex(CONTACT_COLOURS[k])}'>■</span> {k} {c.get(k, 0)}"
            for k in ("sliding", "separating", "blocking")
        )
        + "</p>"
    )
    by_pair = c.get("by_pair") or {}
    if by_pair:
        lines.append(
            "<table cellpadding='2'><tr><th>parts</th><th>sliding</th><th>separating</th>"
            "<th>blocking</th></tr>"
            + "".join(
                f"<tr><td>{k}</td><td>{v['sliding']}</td><td>{v['separating']}</td><td>{v['blocking']}</td></tr>"
                for k, v in by_pair.items()
            )
            + "</table>"
        )
    motion = r.get("motion")
    names = r.get("labels") or r.get("objects") or []
    if motion:
        lines.append(
            "<p>Motion (t; w), last part fixed:<br>"
            + "<br>".join(
                f"{names[i] if i < len(names) else i + 1}: ({m[0]:.3g}, {m[1]:.3g}, {m[2]:.3g}; "
                f"{m[3]:.3g}, {m[4]:.3g}, {m[5]:.3g})"
                for i, m in enumerate(motion)
            )
            + "</p>"
        )
    if r.get("unsupported_contacts"):
        lines.append(f"<p>{len(r['unsupported_contacts'])} curved contact(s) not analysed.</p>")
    return "".join(lines)


def _num(v, fmt: str = ".3g", none: str = "n/a") -> str:
    return none if v is None else format(v, fmt)


def stability_html(d: dict) -> str:
    """core.stability's dict as a short report: holds / mu* / energy slope / tilt margin / play."""
    mu = d.get("min_friction")
    holds = d.get("holds")
    verdict = (
        f"<b style='color:#1a7f1a'>Holds at mu = {d['friction']:g}</b>"
        if holds
        else f"<b style='color:#c00'>Does not hold at mu = {d['friction']:g}</b>"
    )
    need = "no friction needed" if mu == 0 else ("no mu makes it hold" if mu is None else f"mu* = {mu:.3g}")
    slope = d.get("energy_slope")
    lines = [
        verdict,
        f" ({need})<br>",
        f"Without friction: {'stable' if d.get('stable_without_friction') else 'not stable'}; "
        f"energy slope: {_num(slope, '.5g')}"
        + ("" if slope is None else (" (gravity drives the motion)" if slope < 0 else " (gravity resists it)")),
        f"<br>Tilt margin: {_num(d.get('tilt_margin_deg'), '.2f')} deg",
        f"<br>Play: rotation {_num(d.get('max_play_rotation_deg'), '.3g', 'unbounded')} deg, "
        f"translation {_num(d.get('max_play_translation_mm'), '.3g', 'unbounded')} mm",
        f"<br>Contact points carrying force: {d.get('n_carrying')} of {d.get('n_contacts')}",
    ]
    rows = "".join(
        f"<tr><td>{e['labels'][0]} - {e['labels'][1]}</td><td>{e['normal_force']:.4g}</td>"
        f"<td>{e['friction_force']:.4g}</td><td>{e['carrying']}/{e['points']}</td></tr>"
        for e in d.get("contact_forces", [])
    )
    if rows:
        lines.append(
            "<table cellpadding='2'><tr><th>pair</th><th>normal</th><th>friction</th><th>points</th></tr>"
            + rows
            + "</table>"
        )
    return "".join(lines)


class TaskVerify:
    def __init__(self, objects):
        from coordasm_wb.make.verify import part_objects, verify

        self.parts, _ = part_objects(objects)
        self._saved = [
            (o, list(o.ViewObject.DiffuseColor), tuple(o.ViewObject.ShapeColor))
            for o in self.parts
            if o.ViewObject is not None
        ]
        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            self.report = verify(objects, color=True)
        finally:
            QtGui.QApplication.restoreOverrideCursor()
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("Verify coordinate motion")
        lay = QtGui.QVBoxLayout(self.form)
        text = QtGui.QTextBrowser()
        text.setHtml(report_html(self.report))
        text.setMinimumHeight(260)
        lay.addWidget(text)
        self.keep = QtGui.QCheckBox("Keep the contact colours after closing")
        lay.addWidget(self.keep)
        lay.addWidget(self._stability_box(objects))
        FreeCAD.Console.PrintMessage(f"CoordAsm verify: {self.report.get('reason')}\n")

    def _stability_box(self, objects) -> "QtGui.QGroupBox":
        box = QtGui.QGroupBox("Does it hold? (gravity along -Up)")
        form = QtGui.QFormLayout(box)
        self.up = QtGui.QLineEdit("0, 0, 1")
        self.friction = QtGui.QDoubleSpinBox()
        self.friction.setRange(0.0, 10.0)
        self.friction.setDecimals(3)
        self.friction.setSingleStep(0.05)
        self.friction.setValue(0.4)
        self.by_force = QtGui.QCheckBox("Colour the contacts by force")
        run = QtGui.QPushButton("Check stability")
        self.stab_text = QtGui.QTextBrowser()
        self.stab_text.setMinimumHeight(160)
        form.addRow("Up", self.up)
        form.addRow("Friction", self.friction)
        form.addRow(self.by_force)
        form.addRow(run)
        form.addRow(self.stab_text)
        run.clicked.connect(lambda: self._run_stability(objects))
        return box

    def _run_stability(self, objects) -> None:
        from coordasm_wb.make.stability import stability

        try:
            up = [float(x) for x in self.up.text().replace(";", ",").split(",")]
            if len(up) != 3:
                raise ValueError
        except ValueError:
            self.stab_text.setHtml("<b style='color:#c00'>Up must be three numbers X, Y, Z, e.g. 0, 0, 1</b>")
            return
        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            d = stability(objects, up=up, friction=self.friction.value(), color=self.by_force.isChecked())
        except ValueError as exc:  # core.InputError is a ValueError: a bad Up or selection, said in one line
            self.stab_text.setHtml(f"<b style='color:#c00'>{exc}</b>")
            return
        finally:
            QtGui.QApplication.restoreOverrideCursor()
        self.stab_text.setHtml(stability_html(d))
        FreeCAD.Console.PrintMessage(f"CoordAsm stability: holds={d['holds']} mu*={d['min_friction']}\n")

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Close)

    def reject(self):
        if not self.keep.isChecked():
            for o, diffuse, shape_color in self._saved:
                o.ViewObject.ShapeColor = shape_color
                o.ViewObject.DiffuseColor = diffuse
        FreeCADGui.Control.closeDialog()
        return True
