"""Length units of input files.  Everything inside CoordAsm is in millimetres."""

from __future__ import annotations

from core.errors import InputError

# millimetres per unit
UNIT_SCALE: dict[str, float] = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}


def unit_scale(units: str) -> float:
    """Millimetres per `units` (one of mm, cm, m, in); InputError otherwise."""
    try:
        return UNIT_SCALE[str(units).strip().lower()]
    except KeyError:
        raise InputError(f"unknown units {units!r}; use one of: {', '.join(UNIT_SCALE)}") from None
