"""User preferences of the CoordAsm workbench (FreeCAD's user.cfg parameter group).

Everything lives under ``User parameter:BaseApp/Preferences/Mod/CoordAsm``, so it survives restarts and also
applies when FreeCAD is started from a desktop icon (no environment variables there).
"""

from __future__ import annotations

PARAM_PATH = "User parameter:BaseApp/Preferences/Mod/CoordAsm"

# name -> (kind, default); kinds map onto ParameterGrp Get*/Set* methods.
DEFAULTS: dict[str, tuple[str, object]] = {
    "VenvPath": ("String", ""),  # empty: use the .venv/ of this checkout
    "DefaultPreset": ("String", "Tetrahedral 4"),
    "DefaultMaxFaces": ("Int", 3),  # sliding faces per part pair
    "DefaultSeed": ("Int", 0),
    "AnimationSeconds": ("Float", 3.0),  # one play of the disassembly animation
    "ExplodeFactor": ("Float", 0.6),  # full animation distance, times the bbox diagonal
}


def _group():
    import FreeCAD

    return FreeCAD.ParamGet(PARAM_PATH)


def get(name: str):
    """Value of one preference (its default when the user never set it)."""
    kind, default = DEFAULTS[name]
    return getattr(_group(), "Get" + kind)(name, default)


def set(name: str, value) -> None:  # noqa: A001 - mirrors ParameterGrp naming
    kind, _ = DEFAULTS[name]
    getattr(_group(), "Set" + kind)(name, value)
