"""The one source of CoordAsm's colours (RGB, components 0..1): part palette and contact classes.

Used by the STEP/3MF export, the realized parts, the pictures (core.render) and the FreeCAD workbench,
so a part or a contact class looks the same everywhere.  Pure Python: the workbench imports it too.
"""

from __future__ import annotations

RGB = tuple[float, float, float]

# Distinct, print-friendly part colours, cycled for more than 12 parts.
PALETTE: tuple[RGB, ...] = (
    (0.90, 0.32, 0.25),
    (0.25, 0.55, 0.90),
    (0.35, 0.75, 0.35),
    (0.95, 0.75, 0.20),
    (0.60, 0.40, 0.80),
    (0.20, 0.75, 0.75),
    (0.95, 0.55, 0.70),
    (0.55, 0.45, 0.30),
    (0.60, 0.80, 0.20),
    (0.30, 0.30, 0.60),
    (0.85, 0.50, 0.15),
    (0.50, 0.50, 0.50),
)

# Contact classes as the paper's Fig. 4 draws them: sliding faces (they lock every other motion) green,
# separating faces (they open along the motion) blue, blocking faces (they collide) red.
CONTACT_COLOURS: dict[str, RGB] = {
    "sliding": (0.18, 0.63, 0.17),
    "separating": (0.12, 0.47, 0.85),
    "blocking": (0.86, 0.10, 0.12),
}

# Faces in no contact, where a picture or the workbench colours faces by class: neutral light grey, so a
# part colour is never mistaken for a contact class.
NO_CONTACT: RGB = (0.80, 0.80, 0.80)


def part_colour(index: int) -> RGB:
    """The palette colour of part `index` (0-based, in part order)."""
    return PALETTE[index % len(PALETTE)]


def force_colour(x: float) -> RGB:
    """Colour of a contact force relative to the largest one (x in 0..1): blue low, red high."""
    return (0.15 + 0.8 * x, 0.2, 0.95 - 0.8 * x)
