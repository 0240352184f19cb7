"""The workbench uses no FreeCAD API that FreeCAD 1.0 lacks, and imports Qt only through FreeCAD's shim.

Every `FreeCAD.X`, `App.X`, `FreeCADGui.X`, `Gui.X` and `Part.X` the workbench touches must be defined in
freecad-stubs 1.0 (pinned in requirements-dev.txt, installed by `make setup`); read as text, so no FreeCAD
is needed here.  The App and GUI tests (test_freecad_integration.py) run the same code on 0.20.2.
"""

from __future__ import annotations

import ast
import re
import site
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STUBS = {
    "FreeCAD": "FreeCAD-stubs",
    "App": "FreeCAD-stubs",
    "FreeCADGui": "FreeCADGui-stubs",
    "Gui": "FreeCADGui-stubs",
    "Part": "Part-stubs",
}
SOURCES = [*sorted(ROOT.glob("coordasm_wb/**/*.py")), ROOT / "Init.py", ROOT / "InitGui.py"]


def _stub_dir(pkg: str) -> Path | None:
    for base in site.getsitepackages():
        if (Path(base) / pkg).is_dir():
            return Path(base) / pkg
    return None


def _defined(pkg: str) -> set[str]:
    text = "".join(p.read_text(encoding="utf-8") for p in _stub_dir(pkg).glob("*.pyi"))
    return set(re.findall(r"(?:def|class)\s+(\w+)", text)) | set(re.findall(r"^\s*(\w+)\s*[:=]", text, re.M))


@pytest.mark.skipif(_stub_dir("FreeCAD-stubs") is None, reason="freecad-stubs is not installed (make setup)")
def test_workbench_uses_only_the_freecad_1_0_api():
    known = {mod: _defined(pkg) for mod, pkg in STUBS.items()}
    used: dict[str, str] = {}
    for path in SOURCES:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in STUBS:
                used.setdefault(f"{node.value.id}.{node.attr}", f"{path.relative_to(ROOT)}:{node.lineno}")
    assert len(used) > 10  # the scan sees the workbench's calls
    missing = {name: where for name, where in used.items() if name.split(".")[1] not in known[name.split(".")[0]]}
    assert not missing, f"not in FreeCAD 1.0: {missing}"


def test_qt_only_through_freecads_pyside_shim():
    direct = [
        f"{p.relative_to(ROOT)}:{n.lineno}"
        for p in SOURCES
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8")))
        if isinstance(n, (ast.Import, ast.ImportFrom))
        and any(
            m.split(".")[0] in ("PySide2", "PySide6", "PyQt5", "PyQt6")
            for m in ([a.name for a in n.names] if isinstance(n, ast.Import) else [n.module or ""])
        )
    ]
    assert not direct, direct
