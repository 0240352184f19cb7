"""Runs the FreeCAD workbench tests inside FreeCAD itself, each with a fresh HOME (clean user profile).

* tests/freecad/test_app.py under `freecadcmd -t` (App level: create, recompute, change, save, reopen,
  export, re-import, verify, explode, bases), installed the way users install it (scripts/freecad_install.sh).
* tests/freecad/gui_create.py under `xvfb-run freecad` (GUI: workbench, Create command, task panel OK,
  Verify colours, Animate, screenshots checked for non-blank content here too).

Skipped only when FreeCAD (or, for the GUI test, xvfb-run) is not installed; `make setup` installs both.
Set COORDASM_GUI_OUT to keep the screenshots.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FREECADCMD = shutil.which("freecadcmd")
FREECAD = shutil.which("freecad")
XVFB = shutil.which("xvfb-run")

pytestmark = [
    pytest.mark.freecad,
    pytest.mark.skipif(FREECADCMD is None, reason="FreeCAD is not installed (make setup installs it)"),
]


@pytest.fixture(scope="module")
def headless_file(tmp_path_factory):
    """Where the App test leaves a file saved by freecadcmd, for the GUI test to open."""
    return tmp_path_factory.mktemp("shared") / "headless.FCStd"


@pytest.fixture()
def fresh_home(tmp_path):
    """A new HOME with the checkout linked into FreeCAD's user Mod folder by the install script."""
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("COORDASM_VENV", "PYTHONPATH", "PYTHONHOME")}
    env.update(
        HOME=str(home),
        QTWEBENGINE_DISABLE_SANDBOX="1",
        XDG_CONFIG_HOME=str(home / ".config"),
        XDG_DATA_HOME=str(home / ".local" / "share"),
    )
    out = subprocess.run(
        ["bash", str(ROOT / "scripts" / "freecad_install.sh")],
        env=env,
        capture_output=True,
        encoding="utf-8",
        errors="replace",
        timeout=30,
    )
    assert out.returncode == 0, out.stderr
    link = home / ".local" / "share" / "FreeCAD" / "Mod" / "CoordAsm"
    assert link.is_symlink() and link.resolve() == ROOT
    return home, env


def _tail(text: str, n: int = 60) -> str:
    return "\n".join(text.splitlines()[-n:])


def test_freecad_app_tests(fresh_home, headless_file):
    home, env = fresh_home
    env["COORDASM_KEEP_HEADLESS_FILE"] = str(headless_file)
    # freecadcmd: "-M" must not be the first argument (0.20 segfaults); rc 1 on a failing test
    proc = subprocess.run(
        [FREECADCMD, "-t", "test_app", "-M", str(ROOT / "tests" / "freecad")],
        cwd=home,
        env=env,
        capture_output=True,
        encoding="utf-8",
        errors="replace",
        timeout=240,
    )
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, _tail(log)
    assert "Ran " in log and "\nOK" in log, _tail(log)


def test_freecad_joint_from_members(fresh_home):
    """tests/freecad/test_app_joints.py: make_joint on two beams (one part per member, members hidden), a bad
    tool radius marking the feature, MinThickness refused by the thin rule and kept by AllowThin, undo/redo of
    the creation, and the create panel's default directions for a carcass corner of boards (their outer face
    normals)."""
    home, env = fresh_home
    proc = subprocess.run(
        [FREECADCMD, "-t", "test_app_joints", "-M", str(ROOT / "tests" / "freecad")],
        cwd=home,
        env=env,
        capture_output=True,
        encoding="utf-8",
        errors="replace",
        timeout=240,
    )
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, _tail(log)
    assert "Ran 8 tests" in log and "\nOK" in log, _tail(log)


@pytest.mark.gui
@pytest.mark.skipif(FREECAD is None or XVFB is None, reason="FreeCAD GUI or xvfb-run is not installed")
def test_freecad_gui_joint(fresh_home, tmp_path):
    """tests/freecad/gui_joint.py: Create on two selected solids keeps their colours and labels; the panel fits
    the default dock; a mesh or an edge among the selected objects gets one line naming it, no panel."""
    home, env = fresh_home
    env.update(COORDASM_GUI_OUT=str(tmp_path))
    proc = subprocess.run(
        [XVFB, "-a", "-s", "-screen 0 1600x1000x24", FREECAD, str(ROOT / "tests" / "freecad" / "gui_joint.py")],
        cwd=home,
        env=env,
        capture_output=True,
        encoding="utf-8",
        errors="replace",
        timeout=300,
    )
    result_file = tmp_path / "gui_joint_result.json"
    assert result_file.exists(), _tail(proc.stdout + proc.stderr)
    result = json.loads(result_file.read_text())
    assert proc.returncode == 0 and result["ok"], result.get("error") or _tail(proc.stdout + proc.stderr)


@pytest.mark.gui
@pytest.mark.skipif(FREECAD is None or XVFB is None, reason="FreeCAD GUI or xvfb-run is not installed")
def test_freecad_gui_create(fresh_home, tmp_path, headless_file):
    home, env = fresh_home
    out = Path(os.environ.get("COORDASM_GUI_OUT") or tmp_path / "gui")
    out.mkdir(parents=True, exist_ok=True)
    env.update(COORDASM_GUI_OUT=str(out))
    if headless_file.exists():  # written by test_freecad_app_tests (runs first)
        env["COORDASM_HEADLESS_FILE"] = str(headless_file)
    proc = subprocess.run(
        [XVFB, "-a", "-s", "-screen 0 1600x1000x24", FREECAD, str(ROOT / "tests" / "freecad" / "gui_create.py")],
        cwd=home,
        env=env,
        capture_output=True,
        encoding="utf-8",
        errors="replace",
        timeout=300,
    )
    log = proc.stdout + proc.stderr
    result_file = out / "gui_result.json"
    assert result_file.exists(), _tail(log)
    result = json.loads(result_file.read_text())
    assert proc.returncode == 0 and result["ok"], result.get("error") or _tail(log)
    if "COORDASM_HEADLESS_FILE" in env:
        assert any(step.startswith("headless file ") for step in result["steps"]), result["steps"]
    import numpy as np
    from PIL import Image

    for name in ("create.png", "verify.png", "animate.png"):
        px = np.asarray(Image.open(out / name).convert("RGB").resize((200, 150))).reshape(-1, 3)
        drawn = float(np.mean(np.any(px != px[0], axis=1)))  # the corner pixel is the background
        colours = len(np.unique(px // 16, axis=0))
        assert drawn > 0.05 and colours >= 4, f"{name} looks blank: {drawn:.1%} drawn, {colours} colours"
