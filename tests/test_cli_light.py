"""Bad part paths are answered before the geometry kernel is imported (no 6 s build123d/OCP import)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("command", ["verify", "stability"])
def test_missing_part_file_exits_2_without_the_kernel(tmp_path, command):
    code = (
        "import sys\nfrom core.cli import main\n"
        f"rc = main([{command!r}, {str(tmp_path / 'nope.step')!r}, {str(tmp_path)!r}])\n"
        "print(rc, 'build123d' in sys.modules, 'OCP' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.stdout.split() == ["2", "False", "False"]
    assert out.stderr.strip().count("\n") == 0 and "file not found" in out.stderr and "nope.step" in out.stderr
