"""Export an assembly's parts: STEP (part names and colours), IGES, STL (one file, or one per part).

STEP: with the GUI up, `ImportGui.export` writes names and the view colours.  Headless `Import.export` keeps
names but drops colours in 0.20, so there the parts go through core's writer (build123d, labels and colours
kept).  IGES keeps no part names in any route.
"""

from __future__ import annotations

import os

import FreeCAD

from coordasm_wb import bridge
from coordasm_wb.make.verify import is_assembly
from coordasm_wb.objects.assembly import parts_of


def export_objects(objects) -> tuple[list, str]:
    """(part objects in order, assembly label) from an assembly or a list of objects with shapes."""
    objects = list(objects if isinstance(objects, (list, tuple)) else [objects])
    out, name = [], "Assembly"
    for o in objects:
        if is_assembly(o):
            kids = parts_of(o)
            if not kids:
                raise ValueError(f"{o.Label} has no parts to export ({o.Status}); recompute it first")
            out.extend(kids)
            name = o.Label
        elif getattr(o, "Shape", None) is not None and not o.Shape.isNull():
            out.append(o)
        else:
            raise ValueError(f"{o.Label} has no shape to export")
    if not out:
        raise ValueError("nothing to export: select an assembly or parts")
    return out, name


def _check_path(path: str, exts: tuple[str, ...]) -> str:
    path = os.path.abspath(os.path.expanduser(str(path)))
    if not path.lower().endswith(exts):
        raise ValueError(f"{path}: the file name must end with {' or '.join(exts)}")
    folder = os.path.dirname(path)
    if not os.path.isdir(folder):
        raise ValueError(f"{folder} does not exist; create the folder first")
    return path


def _placed_shape(o):
    shape = o.Shape.copy()  # o.Shape already carries o.Placement (exploded views export as shown)
    return shape


def _labelled_b3d(parts) -> list:
    """The part objects as build123d solids carrying the FreeCAD label and part colour."""
    from coordasm_wb import env
    from core.colours import part_colour

    io_export = env.require_stage("core.io.export", "exporter")
    solids = [bridge.fc_to_b3d(_placed_shape(o)) for o in parts]
    colours = [tuple(getattr(o, "CoordAsmColor", None) or part_colour(i))[:3] for i, o in enumerate(parts)]
    return io_export, io_export.labelled_parts(solids, [o.Label for o in parts], colours)


def export_step(objects, path: str) -> str:
    """Write one named, coloured solid per part to a STEP AP214 file; returns the path."""
    path = _check_path(path, (".step", ".stp"))
    parts, name = export_objects(objects)
    if FreeCAD.GuiUp:
        import ImportGui

        ImportGui.export(parts, path)  # names and the colours shown in the 3D view
    else:
        io_export, solids = _labelled_b3d(parts)
        io_export.write_step(solids, path, label=name)
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        raise RuntimeError(f"STEP export wrote nothing to {path}")
    return path


def export_iges(objects, path: str) -> str:
    """Write the parts to IGES as B-rep solids (IGES keeps no part names).

    FreeCAD's own IGES writer takes its B-rep mode from a preference read once at start-up (default: loose
    faces), so the parts go through core's writer, which always writes solids."""
    path = _check_path(path, (".iges", ".igs"))
    parts, _ = export_objects(objects)
    io_export, solids = _labelled_b3d(parts)
    io_export.write_iges(solids, path)
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        raise RuntimeError(f"IGES export wrote nothing to {path}")
    return path


def export_stl(objects, path: str, per_part: bool = False, deflection: float | None = None) -> list[str]:
    """Write STL: all parts into `path`, or with per_part one file `<stem>_<part label>.stl` each.

    deflection: max chord error in mm; default 0.1 % of the bounding-box diagonal.
    """
    import Mesh
    import MeshPart

    path = _check_path(path, (".stl",))
    parts, _ = export_objects(objects)
    box = FreeCAD.BoundBox()
    for o in parts:
        box.add(o.Shape.BoundBox)
    lin = float(deflection) if deflection else 1e-3 * box.DiagonalLength
    meshes = [
        MeshPart.meshFromShape(Shape=_placed_shape(o), LinearDeflection=lin, AngularDeflection=0.35, Relative=False)
        for o in parts
    ]
    if not per_part:
        merged = Mesh.Mesh()
        for m in meshes:
            merged.addMesh(m)
        merged.write(path)
        written = [path]
    else:
        stem = path[:-4]
        written = []
        for o, m in zip(parts, meshes):
            safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in o.Label)
            p = f"{stem}_{safe}.stl"
            m.write(p)
            written.append(p)
    for p in written:
        if not os.path.isfile(p) or os.path.getsize(p) == 0:
            raise RuntimeError(f"STL export wrote nothing to {p}")
    return written
