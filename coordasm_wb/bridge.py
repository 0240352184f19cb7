"""Move shapes between FreeCAD (its OCCT 7.6, `Part`) and build123d (the OCP wheel's OCCT 7.9).

The two OCCT builds live in one process without clashing, but their C++ objects cannot be passed across, so
shapes travel as BREP text (exact: no tessellation, no tolerance change).  Meshes go through `core`'s mesh
path (repair, decimation, B-rep conversion) from the mesh's own points and facets.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from typing import Any

import FreeCAD
import Part


def fc_to_b3d(shape: "Part.Shape"):
    """A FreeCAD shape (placement applied) as a build123d shape."""
    import build123d as bd

    if shape.isNull():
        raise ValueError("the FreeCAD shape is empty")
    fd, path = tempfile.mkstemp(suffix=".brep", prefix="coordasm_")
    os.close(fd)
    try:
        shape.exportBrep(path)  # keeps the shape's Placement as its location
        out = bd.import_brep(path)
    finally:
        os.unlink(path)
    solids = out.solids()
    if len(solids) == 1:
        return solids[0]
    return out


def b3d_to_fc(shape) -> "Part.Shape":
    """A build123d (or OCP TopoDS) shape as a FreeCAD Part.Shape."""
    import io

    import build123d as bd

    if not isinstance(shape, bd.Shape):
        shape = bd.Shape.cast(shape)
    buf = io.BytesIO()
    if not bd.export_brep(shape, buf):
        raise RuntimeError("build123d could not write the shape as BREP")
    out = Part.Shape()
    out.importBrepFromString(buf.getvalue().decode("ascii"))
    if out.isNull():
        raise RuntimeError("FreeCAD could not read the BREP text of a build123d shape")
    return out


def mesh_arrays(mesh) -> tuple[Any, Any]:
    """(vertices (n, 3) mm, faces (m, 3) int) of a FreeCAD Mesh.Mesh, placement applied."""
    import numpy as np

    points, facets = mesh.Topology  # points with the mesh's placement applied
    v = np.array([(p.x, p.y, p.z) for p in points], dtype=float).reshape(-1, 3)
    f = np.array(facets, dtype=np.int64).reshape(-1, 3)
    return v, f


def write_obj(mesh, path: str) -> None:
    """The mesh's points and facets as an exact Wavefront OBJ (shared vertices, no tessellation change)."""
    v, f = mesh_arrays(mesh)
    if len(f) == 0:
        raise ValueError("the mesh has no triangles")
    with open(path, "w") as fh:
        fh.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in v.tolist())
        fh.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f.tolist())


@contextlib.contextmanager
def design_input(obj):
    """What core.design gets for a FreeCAD object: a build123d solid, or for a Mesh object a temporary OBJ of its
    points and facets, so core's mesh path (repair, decimation, B-rep conversion, report) does the work."""
    if obj is None:
        raise ValueError("no base object: link a solid (Part, PartDesign Body or Mesh object) in 'Base'")
    if obj.isDerivedFrom("Mesh::Feature"):
        fd, path = tempfile.mkstemp(suffix=".obj", prefix="coordasm_mesh_")
        os.close(fd)
        try:
            mesh = obj.Mesh.copy()
            mesh.Placement = obj.Placement
            write_obj(mesh, path)
            yield path
        finally:
            os.unlink(path)
        return
    yield base_solid_of(obj)


def base_solid_of(obj):
    """The build123d solid of a Part feature or PartDesign Body (its tip); ValueError naming the defect."""
    shape = getattr(obj, "Shape", None)
    if shape is None or shape.isNull():
        raise ValueError(f"{obj.Label} has no shape; recompute it or pick a solid")
    solids = shape.Solids
    if not solids:
        raise ValueError(
            f"{obj.Label} has no solid (it has {len(shape.Faces)} faces); pick a closed solid, "
            "or make one with Part > Convert to solid"
        )
    if len(solids) > 1:
        raise ValueError(f"{obj.Label} has {len(solids)} solids; fuse them into one solid first")
    if not solids[0].isValid():
        raise ValueError(f"{obj.Label} is not a valid solid; run Part > Check geometry and repair it")
    return fc_to_b3d(solids[0])


def vector_list(directions) -> list["FreeCAD.Vector"]:
    """App.Vectors from App.Vectors, triples or an (n, 3) array."""
    out = []
    for d in directions:
        if isinstance(d, FreeCAD.Vector):
            out.append(FreeCAD.Vector(d))
        else:
            x, y, z = (float(c) for c in d)
            out.append(FreeCAD.Vector(x, y, z))
    return out


def triples(vectors) -> list[list[float]]:
    return [[float(v.x), float(v.y), float(v.z)] for v in vectors]
