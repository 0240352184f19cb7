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


def _add_object(mesher, v: np.ndarray, f: np.ndarray, label: str, rgb: tuple[float, float, float]) -> None:
    from build123d.mesher import Lib3MF

    obj = mesher.model.AddMeshObject()
    pos = [Lib3MF.Position((ctypes.c_float * 3)(*p)) for p in v.tolist()]
    tri = [Lib3MF.Triangle((ctypes.c_uint * 3)(*t)) for t in f.tolist()]
    obj.SetGeometry(pos, tri)
    obj.SetName(label)
    obj.SetPartNumber(label)
    group = mesher.model.AddBaseMaterialGroup()
    mat = group.AddMaterial(Name=label, DisplayColor=mesher.wrapper.FloatRGBAToColor(*rgb, 1.0))
    obj.SetObjectLevelProperty(group.GetResourceID(), mat)
    if not obj.IsManifoldAndOriented():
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
        _add_object(mesher, v, f, label, rgb)
        path = folder / f"{_name(label)}.3mf"
        mesher.write(str(path))
        out.append(path)
    mesher = bd.Mesher()
    for (v, f), label, rgb in zip(meshes, labels, colors):
        _add_object(mesher, v, f, label, rgb)
    path = folder / "assembly.3mf"
    mesher.write(str(path))
    out.append(path)
    return out
