"""Direction presets offered by the workbench: the names shown in FreeCAD, mapped to core's presets.

core.kinematic_design.presets is the one definition (the CLI's --preset uses it too); "Spread n" becomes core's
"sphere<n>", which also avoids near-coplanar hull facets that would leave the contact graph flexible.
The three closed-form presets are repeated here only so that a panel can fill its table when core cannot be
imported (the design itself needs core anyway).
"""

from __future__ import annotations

import math

CUSTOM = "Custom"
PRESETS = ["Planar 3", "Tetrahedral 4", "Octahedral 6", "Spread n", CUSTOM]
CORE_NAMES = {"Planar 3": "planar3", "Tetrahedral 4": "tetra4", "Octahedral 6": "octa6"}

_CLOSED_FORM = {
    "planar3": [[math.cos(a), math.sin(a), 0.0] for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3)],
    "tetra4": [[c / math.sqrt(3) for c in v] for v in ([1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1])],
    "octa6": [[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0], [0, 0, -1.0]],
}


def core_name(name: str, n: int = 5) -> str:
    if name in CORE_NAMES:
        return CORE_NAMES[name]
    if name == "Spread n":
        if not 2 <= int(n) <= 30:
            raise ValueError(f"'Spread n' needs 2 to 30 parts, got {n}")
        return f"sphere{int(n)}"
    raise ValueError(f"unknown preset {name!r}; choose one of: {', '.join(PRESETS[:-1])}")


def preset_directions(name: str, n: int = 5) -> list[list[float]]:
    """Unit directions of preset `name` (one per part); `n` is the part count of "Spread n"."""
    key = core_name(name, n)
    try:
        from core.kinematic_design.presets import preset_directions as core_preset
    except ImportError:
        if key in _CLOSED_FORM:
            return [list(v) for v in _CLOSED_FORM[key]]
        from coordasm_wb.env import require_core

        require_core()  # raises CoreUnavailable with the reason and the fix
        raise
    return [[float(c) for c in d] for d in core_preset(key)]
