"""Directions files: JSON {"directions": [[x, y, z], ...]}, one direction per part, in part order."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from core.errors import InputError


def read_directions(path: str | Path) -> np.ndarray:
    """Read and sanity-check a directions file; InputError names what is wrong."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"directions file {p} is a folder, not a directions file; give a JSON file")
    if not p.exists():  # a pipe is fine: `--directions <(...)`, /dev/stdin
        raise InputError(f"directions file {p} does not exist")
    try:
        data = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"directions file {p} is not valid JSON ({exc})") from None
    if not isinstance(data, dict) or "directions" not in data:
        raise InputError(f'directions file {p} must hold an object like {{"directions": [[0, 0, 1], ...]}}')
    try:
        d = np.array(data["directions"], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"directions file {p}: every direction must be three numbers [x, y, z]") from None
    if d.ndim != 2 or d.shape[1] != 3:
        raise InputError(f"directions file {p}: every direction must be three numbers [x, y, z]")
    return d
