"""The create panel's thin-material fields: min thickness (0: core's 2 % of the bounding-box diagonal) and
allow thin.  Core checks the value when the feature recomputes (core.fabrication.thickness)."""

from __future__ import annotations

from PySide import QtGui


class ThinFields:
    """Two form rows; `load(obj)` shows a feature's values, `apply(obj)` writes them back."""

    def __init__(self, form) -> None:
        self.min_thickness = QtGui.QDoubleSpinBox()
        self.min_thickness.setRange(0.0, 999.0)  # as wide as the other lengths' fields
        self.min_thickness.setDecimals(3)
        self.min_thickness.setSuffix(" mm")
        self.min_thickness.setSpecialValueText("2 % diag")  # shown at 0: core's default, 2 % of the diagonal
        self.min_thickness.setToolTip("Thinnest material the cuts may leave; 0: 2 % of the bounding-box diagonal")
        self.allow_thin = QtGui.QCheckBox("keep thin")
        self.allow_thin.setToolTip("Keep a design that breaks the thin-material rule (Status says where)")
        form.addRow("Min thickness", self.min_thickness)
        form.addRow("Allow thin", self.allow_thin)

    def load(self, obj) -> None:
        self.min_thickness.setValue(obj.MinThickness.Value)
        self.allow_thin.setChecked(bool(obj.AllowThin))

    def values(self) -> dict:
        """make_assembly's keyword arguments."""
        return {"min_thickness": self.min_thickness.value(), "allow_thin": self.allow_thin.isChecked()}

    def apply(self, obj) -> None:
        v = self.values()
        obj.MinThickness, obj.AllowThin = v["min_thickness"], v["allow_thin"]
