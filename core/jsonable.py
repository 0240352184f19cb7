"""The one conversion of results to JSON: numpy values, paths, dataclasses and sets made plain.

`plain` is json.dumps's `default=` hook (design.json, explore output); `strict` also turns every
non-finite float into None (JSON null), for `--json` output and reports that must be strictly valid JSON.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np


def plain(x: Any) -> Any:
    """A JSON-serialisable stand-in for x (one level); TypeError for a type JSON cannot hold."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    if hasattr(x, "to_dict"):
        return x.to_dict()
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return dataclasses.asdict(x)
    if isinstance(x, (set, tuple)):
        return list(x)
    raise TypeError(f"cannot write {type(x).__name__} to JSON")


def strict(x: Any) -> Any:
    """A copy of x with every non-finite float replaced by None (JSON null), numpy values made plain."""
    if isinstance(x, dict):
        return {str(k): strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict(v) for v in x]
    if isinstance(x, bool) or x is None or isinstance(x, (str, int)):
        return x
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    return strict(plain(x))
