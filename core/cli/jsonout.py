"""`--json` output: one strictly valid JSON object on stdout (no NaN or Infinity: those become null)."""
from __future__ import annotations

import json
import math
import sys
from typing import Any


def strict(x: Any) -> Any:
    """A copy of x with every non-finite float replaced by None (JSON null), numpy values made plain."""
    from core.io.export import _jsonable

    if isinstance(x, dict):
        return {str(k): strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict(v) for v in x]
    if isinstance(x, bool) or x is None or isinstance(x, (str, int)):
        return x
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    return strict(_jsonable(x))


def print_json(obj: Any) -> None:
    """Write obj to stdout as indented, strictly valid JSON and a newline."""
    sys.stdout.write(json.dumps(strict(obj), indent=1, allow_nan=False) + "\n")
