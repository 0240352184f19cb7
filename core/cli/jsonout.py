"""`--json` output: one strictly valid JSON object on stdout (no NaN or Infinity: those become null)."""

from __future__ import annotations

import json
import sys
from typing import Any

from core.jsonable import strict


def print_json(obj: Any) -> None:
    """Write obj to stdout as indented, strictly valid JSON and a newline."""
    sys.stdout.write(json.dumps(strict(obj), indent=1, allow_nan=False) + "\n")
