"""The create panel's fabrication fields: process (default / cnc3), tool radius and max setups.

Tool radius and max setups apply to cnc3 only and are disabled otherwise; the values are validated by
core when the feature recomputes (core.process.options), so the panel shows core's one-line reason."""

from __future__ import annotations

from PySide import QtGui

from coordasm_wb.objects.process import PROCESSES


class ProcessFields:
    """Three form rows; `load(obj)` shows a feature's values, `apply(obj)` writes them back."""

    def __init__(self, form) -> None:
        self.process = QtGui.QComboBox()
        self.process.addItems(PROCESSES)
        self.process.setToolTip("cnc3: every part cut alone on a 3-axis machine with a flat end mill")
        self.tool_radius = QtGui.QDoubleSpinBox()
        self.tool_radius.setRange(0.01, 100.0)
        self.tool_radius.setDecimals(3)
        self.tool_radius.setSuffix(" mm")
        self.tool_radius.setValue(3.0)
        self.max_setups = QtGui.QSpinBox()
        self.max_setups.setRange(1, 6)
        self.max_setups.setValue(3)
        form.addRow("Process", self.process)
        form.addRow("Tool radius", self.tool_radius)
        self.max_setups.setToolTip("cnc3: most setups (tool-axis directions) per part")
        form.addRow("Max setups", self.max_setups)
        self.process.currentTextChanged.connect(self._enable)
        self._enable(self.process.currentText())

    def _enable(self, name: str) -> None:
        for w in (self.tool_radius, self.max_setups):
            w.setEnabled(name == "cnc3")

    def load(self, obj) -> None:
        self.process.setCurrentText(str(obj.Process))
        self.tool_radius.setValue(obj.ToolRadius.Value)
        self.max_setups.setValue(int(obj.MaxSetups))

    def values(self) -> dict:
        """make_assembly's keyword arguments."""
        return {
            "process": self.process.currentText(),
            "tool_radius": self.tool_radius.value(),
            "max_setups": self.max_setups.value(),
        }

    def apply(self, obj) -> None:
        v = self.values()
        obj.Process, obj.ToolRadius, obj.MaxSetups = v["process"], v["tool_radius"], v["max_setups"]
