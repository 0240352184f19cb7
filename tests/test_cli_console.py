"""The `coordasm` entry point (core.cli.console): main()'s output, exit code and exit handlers, without the
interpreter's teardown (docs/design.md section 17.9)."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

from tests.peg_assembly import peg_assembly

ROOT = Path(__file__).resolve().parents[1]
# runs one command through `how` (console, or main as a plain script would); an exit handler leaves a mark
SCRIPT = """
import atexit, sys
from pathlib import Path
atexit.register(lambda: Path({mark!r}).write_text("ran"))
sys.argv = ["coordasm", *{argv!r}]
from core.cli import console, main
console() if {how!r} == "console" else sys.exit(main())
"""


def _untimed(text: str) -> list[str]:
    """The lines of a command's output but its timings."""
    return [line for line in text.splitlines() if not line.startswith("time:")]


def _run(tmp: Path, how: str, argv: list[str]) -> tuple[subprocess.CompletedProcess, bool]:
    mark = tmp / f"atexit_{how}"
    mark.unlink(missing_ok=True)
    code = SCRIPT.format(mark=str(mark), argv=argv, how=how)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    return out, mark.exists()


def test_console_prints_and_exits_as_main(tmp_path):
    argv = ["verify", str(peg_assembly(tmp_path))]
    plain, plain_mark = _run(tmp_path, "main", argv)
    fast, fast_mark = _run(tmp_path, "console", argv)
    assert plain.returncode == fast.returncode == 0  # the peg comes out along +z: a unique motion
    assert _untimed(fast.stdout) == _untimed(plain.stdout) and "peg" in fast.stdout
    assert fast.stderr == plain.stderr
    assert plain_mark and fast_mark


def test_console_bad_input_is_one_line_and_exit_2(tmp_path):
    fast, mark = _run(tmp_path, "console", ["verify", str(tmp_path / "nope.step")])
    assert fast.returncode == 2 and mark
    assert fast.stderr.strip().count("\n") == 0 and "nope.step" in fast.stderr


def test_the_installed_command_is_console():
    with open(ROOT / "pyproject.toml", "rb") as fh:
        assert tomllib.load(fh)["project"]["scripts"]["coordasm"] == "core.cli:console"
