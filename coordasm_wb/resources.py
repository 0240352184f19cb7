"""Paths of the workbench's resources (icons, .ui files) inside the checkout."""

from __future__ import annotations

import os

from coordasm_wb.env import checkout_dir


def icon(name: str) -> str:
    """Absolute path of Resources/icons/<name>.svg."""
    return os.path.join(checkout_dir(), "Resources", "icons", name + ".svg")


def ui(name: str) -> str:
    return os.path.join(checkout_dir(), "Resources", "ui", name + ".ui")
