"""A two-part test assembly: a 10 mm square peg in a 40 x 40 x 20 mm block (a unique motion along z)."""

from __future__ import annotations

from pathlib import Path

import build123d as bd


def peg_assembly(tmp: Path) -> Path:
    """Write the peg and its block as one STEP (labels "peg", "block") into tmp; return its path."""
    block = bd.Solid.make_box(40, 40, 20).moved(bd.Location((-20, -20, 0)))
    peg = bd.Solid.make_box(10, 10, 30).moved(bd.Location((-5, -5, 5)))
    block = (block - peg).solids()[0]
    peg.label, block.label = "peg", "block"
    path = tmp / "peg.step"
    bd.export_step(bd.Compound(children=[peg, block]), str(path))
    return path
