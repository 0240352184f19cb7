"""One colour table for the whole project (core.colours), drawn as the paper's Fig. 4 draws it.

The pictures (core.render) and the workbench both take their colours from it: test_render finds these exact
colours in the rendered contact picture, tests/freecad/gui_create.py finds them on the verified faces in
FreeCAD, and the scan below fails as soon as any other module writes its own palette or class table.
"""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import numpy as np

from core.colours import CONTACT_COLOURS, NO_CONTACT, PALETTE, force_colour, part_colour

ROOT = Path(__file__).resolve().parents[1]
CLASSES = {"sliding", "separating", "blocking"}


def test_contact_classes_are_coloured_as_in_fig4():
    """Sliding green, separating blue, blocking red: the dominant channel of each, by a clear margin."""
    for cls, channel in (("sliding", 1), ("separating", 2), ("blocking", 0)):
        rgb = np.array(CONTACT_COLOURS[cls])
        others = np.delete(rgb, channel)
        assert rgb[channel] > others.max() + 0.2, (cls, rgb)
    assert set(CONTACT_COLOURS) == CLASSES


def test_part_colours_are_distinct_and_never_a_contact_class():
    colours = [np.array(c) for c in PALETTE]
    assert min(np.linalg.norm(a - b) for a, b in itertools.combinations(colours, 2)) > 0.1
    for c in colours:
        assert all(np.linalg.norm(c - np.array(v)) > 0.1 for v in [*CONTACT_COLOURS.values(), NO_CONTACT])
    assert part_colour(len(PALETTE)) == PALETTE[0]  # cycles for more parts than colours


def test_force_scale_runs_from_blue_to_red():
    low, high = np.array(force_colour(0.0)), np.array(force_colour(1.0))
    assert low.argmax() == 2 and high.argmax() == 0


def _rgb_literal(node) -> bool:
    return (
        isinstance(node, ast.Tuple)
        and len(node.elts) == 3
        and all(isinstance(e, ast.Constant) and isinstance(e.value, float) for e in node.elts)
    )


def test_no_other_module_keeps_its_own_colour_table():
    """A dict of contact classes to RGB literals, or a list of 4+ RGB literals, only in core/colours.py."""
    offenders = []
    for path in sorted([*ROOT.glob("core/**/*.py"), *ROOT.glob("coordasm_wb/**/*.py")]):
        if path == ROOT / "core" / "colours.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Dict):
                keys = {k.value for k in node.keys if isinstance(k, ast.Constant)}
                if keys & CLASSES and any(_rgb_literal(v) for v in node.values):
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} contact colours")
            if isinstance(node, (ast.List, ast.Tuple)) and sum(_rgb_literal(e) for e in node.elts) >= 4:
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} a palette")
            if (
                isinstance(node, ast.List)
                and sum(
                    isinstance(e, ast.Constant) and str(e.value).startswith("#") and len(str(e.value)) == 7
                    for e in node.elts
                )
                >= 4
            ):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} a hex palette")
    assert not offenders, offenders
