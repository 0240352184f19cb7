"""CoordAsm for FreeCAD: coordinate-motion assemblies as parametric features.

Scripting (FreeCAD Python console or `freecadcmd` scripts), one function per GUI command:

    import coordasm_wb
    asm = coordasm_wb.make_assembly(base, [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)], teeth_per_pair=3)
    asm.Group                              # the parts, in part order
    report = coordasm_wb.verify([asm])     # core.verify's report (dict) + per-face contact classes
    joint = coordasm_wb.make_joint([rail, post])   # one part per member, directions = member axes
    coordasm_wb.explode(asm, 0.5)          # parts half way along the disassembly motion (0 = assembled)
    coordasm_wb.export_step(asm, "/tmp/assembly.step")   # also export_iges, export_stl

The App side (objects/, make/) imports no GUI module; viewproviders/, commands/, taskpanels/ are GUI only.
"""

from __future__ import annotations

__all__ = [
    "make_assembly",
    "make_joint",
    "verify",
    "stability",
    "explode",
    "export_step",
    "export_iges",
    "export_stl",
    "setup_environment",
]


def setup_environment():
    """Find the venv and make `core` importable (done at FreeCAD start-up by Init.py); returns the state."""
    from coordasm_wb.env import setup

    return setup()


def make_assembly(base, directions=None, **options):
    from coordasm_wb.make.make_assembly import make_assembly as _make

    return _make(base, directions, **options)


make_assembly.__doc__ = "See coordasm_wb.make.make_assembly.make_assembly."


def make_joint(members, directions=None, **options):
    from coordasm_wb.make.make_joint import make_joint as _make

    return _make(members, directions, **options)


make_joint.__doc__ = "See coordasm_wb.make.make_joint.make_joint."


def stability(
    objects, up=(0.0, 0.0, 1.0), friction: float = 0.4, directions=None, gap: float | None = None, color: bool = False
) -> dict:
    from coordasm_wb.make.stability import stability as _stability

    return _stability(objects, up=up, friction=friction, directions=directions, gap=gap, color=color)


def verify(objects, directions=None, gap: float | None = None, color: bool = True) -> dict:
    from coordasm_wb.make.verify import verify as _verify

    return _verify(objects, directions=directions, gap=gap, color=color)


def explode(assembly, fraction: float, distance: float | None = None) -> float:
    from coordasm_wb.make.explode import explode as _explode

    return _explode(assembly, fraction, distance)


def export_step(objects, path: str) -> str:
    from coordasm_wb.make.export import export_step as _f

    return _f(objects, path)


def export_iges(objects, path: str) -> str:
    from coordasm_wb.make.export import export_iges as _f

    return _f(objects, path)


def export_stl(objects, path: str, per_part: bool = False, deflection: float | None = None) -> list[str]:
    from coordasm_wb.make.export import export_stl as _f

    return _f(objects, path, per_part=per_part, deflection=deflection)
