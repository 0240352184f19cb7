"""Write triangle-mesh parts as they are (no re-tessellation): one binary STL per part, and 3MF files.

Used for mesh inputs, whose parts are cut at full resolution (core.io.mesh_parts).  Both formats store
single-precision coordinates (STL by definition, 3MF through lib3mf), about 1e-7 of the model size.
Names follow core.io.export: `<label>.stl`, `<label>.3mf`, `assembly.3mf` with one object per part.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Sequence

import numpy as np


def _name(label: str) -> str:
    from core.io.export import _safe_name

    return _safe_name(label)


def write_mesh_stl(
    meshes: Sequence[tuple[np.ndarray, np.ndarray]], labels: Sequence[str], folder: str | Path
) -> list[Path]:
    """One binary STL per part, named after its label."""
    import trimesh

    out = []
    for (v, f), label in zip(meshes, labels):
        path = Path(folder) / f"{_name(label)}.stl"
        trimesh.Trimesh(v, f, process=False).export(str(path), file_type="stl")
        out.append(path)
    return out


def _set_geometry(obj, v: np.ndarray, f: np.ndarray) -> None:
    """obj.SetGeometry(v, f) straight from numpy buffers.

    The binding's SetGeometry takes one ctypes struct per vertex and per triangle (8.7 s CPU for an
    82k-triangle part); Position and Triangle are packed float32[3] and uint32[3], so the arrays are the
    buffers the library reads."""
    from build123d.mesher import Lib3MF

    pos = np.ascontiguousarray(v, dtype=np.float32)
    tri = np.ascontiguousarray(f, dtype=np.uint32)
    lib = obj._wrapper
    lib.checkError(
        obj,
        lib.lib.lib3mf_meshobject_setgeometry(
            obj._handle,
            ctypes.c_uint64(len(pos)),
            (Lib3MF.Position * len(pos)).from_buffer(pos),
            ctypes.c_uint64(len(tri)),
            (Lib3MF.Triangle * len(tri)).from_buffer(tri),
        ),
    )


def _add_object(mesher, v: np.ndarray, f: np.ndarray, label: str, rgb: tuple[float, float, float], check: bool) -> None:
    """Add one named, coloured part; check: lib3mf's own closed-and-oriented test (1.8 s at 82k triangles,
    so each part is tested once, in its own file, not again in assembly.3mf)."""
    obj = mesher.model.AddMeshObject()
    _set_geometry(obj, v, f)
    obj.SetName(label)
    obj.SetPartNumber(label)
    group = mesher.model.AddBaseMaterialGroup()
    mat = group.AddMaterial(Name=label, DisplayColor=mesher.wrapper.FloatRGBAToColor(*rgb, 1.0))
    obj.SetObjectLevelProperty(group.GetResourceID(), mat)
    if check and not obj.IsManifoldAndOriented():
        raise RuntimeError(f"3MF export: part {label!r} is not a closed, oriented mesh")
    mesher.model.AddBuildItem(obj, mesher.wrapper.GetIdentityTransform())


def write_mesh_3mf(
    meshes: Sequence[tuple[np.ndarray, np.ndarray]],
    labels: Sequence[str],
    colors: Sequence[tuple[float, float, float]],
    folder: str | Path,
) -> list[Path]:
    """One 3MF per part and `assembly.3mf` with one named, coloured object per part."""
    import build123d as bd

    folder = Path(folder)
    out = []
    for (v, f), label, rgb in zip(meshes, labels, colors):
        mesher = bd.Mesher()
        _add_object(mesher, v, f, label, rgb, check=True)
        path = folder / f"{_name(label)}.3mf"
        mesher.write(str(path))
        out.append(path)
    mesher = bd.Mesher()
    for (v, f), label, rgb in zip(meshes, labels, colors):
        _add_object(mesher, v, f, label, rgb, check=False)  # the same triangles, checked above
    path = folder / "assembly.3mf"
    mesher.write(str(path))
    out.append(path)
    return out
