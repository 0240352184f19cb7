"""Task panel: a slider and a play button that move an assembly's parts along its disassembly motion."""

from __future__ import annotations

import FreeCADGui
from PySide import QtCore, QtGui as QtWidgets  # FreeCAD's shim: its QtGui holds the widgets too

from coordasm_wb import preferences
from coordasm_wb.make.explode import explode, motion_of

STEPS = 200
FRAME_MS = 30


class TaskAnimate:
    def __init__(self, assembly):
        self.obj = assembly
        motion_of(assembly)  # raises with the reason when there is no motion to show
        self.form = QtWidgets.QWidget()
        self.form.setWindowTitle(f"Animate {assembly.Label}")
        lay = QtWidgets.QVBoxLayout(self.form)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.slider.setRange(0, STEPS)
        row = QtWidgets.QHBoxLayout()
        self.play = QtWidgets.QPushButton("Play")
        self.distance = QtWidgets.QDoubleSpinBox()
        self.distance.setRange(0.1, 1e6)
        self.distance.setSuffix(" mm")
        row.addWidget(self.play)
        row.addWidget(QtWidgets.QLabel("Distance"))
        row.addWidget(self.distance)
        lay.addWidget(QtWidgets.QLabel("Assembled ← → apart"))
        lay.addWidget(self.slider)
        lay.addLayout(row)
        self.distance.setValue(explode(assembly, 0.0))
        self.timer = QtCore.QTimer()
        self.timer.setInterval(FRAME_MS)
        self.timer.timeout.connect(self._tick)
        self.slider.valueChanged.connect(self._move)
        self.distance.valueChanged.connect(lambda _v: self._move(self.slider.value()))
        self.play.clicked.connect(self._toggle)
        self._dir = 1

    def _move(self, value: int) -> None:
        explode(self.obj, value / STEPS, self.distance.value())
        FreeCADGui.updateGui()

    def _toggle(self) -> None:
        if self.timer.isActive():
            self.timer.stop()
            self.play.setText("Play")
        else:
            self.timer.start()
            self.play.setText("Pause")

    def _tick(self) -> None:
        step = max(1, round(STEPS * FRAME_MS / (1000.0 * float(preferences.get("AnimationSeconds")))))
        v = self.slider.value() + self._dir * step
        if v >= STEPS or v <= 0:
            self._dir = -self._dir  # there and back
            v = min(max(v, 0), STEPS)
        self.slider.setValue(v)

    def getStandardButtons(self):
        return int(QtWidgets.QDialogButtonBox.Close)

    def reject(self):
        self.timer.stop()
        explode(self.obj, 0.0)  # parts back in place
        FreeCADGui.Control.closeDialog()
        return True
