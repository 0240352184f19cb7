"""The checks on a part file's path that need no geometry kernel (missing, a folder, unreadable).

core.io.parts runs them before reading; the verify and stability commands run them on their
arguments before importing the kernel, so a mistyped path is answered in 0.5 s, not after the
6 s build123d/OCP import.
"""

from __future__ import annotations

import os
from pathlib import Path

from core.errors import InputError


def check_part_file(path: Path) -> None:
    """InputError naming the problem when `path` cannot be a readable part file."""
    if not path.exists():
        raise InputError(f"file not found: {path}; check the path")
    if path.is_dir():
        raise InputError(f"{path} is a folder, not a STEP, BREP or mesh file")
    if not os.access(path, os.R_OK):
        raise InputError(f"cannot read {path}: permission denied")
