"""The global shape to split: a file (STEP, BREP, STL, OBJ, PLY), a built-in name, or an in-memory solid.

`load_shape(spec)` returns a LoadedShape (build123d Solid in mm, info dict, a mesh's triangles).  Exactly one solid is required: a file with
several solids, a shell or only faces is refused with an InputError naming what was found.

Units: STEP files carry their own unit and OCCT reads them in millimetres, so `units` does not apply to
them; BREP and mesh files carry none, and `units` (mm, cm, m, in) says what one file unit is.  Built-in
shapes are in millimetres.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from core.errors import InputError
from core.io.mesh import DEFAULT_MESH_FACES, DEFAULT_MAX_HOLE, MESH_SUFFIXES, prepare_full_mesh, solid_from_prepared
from core.io.quiet import kernel_chatter
from core.io.units import unit_scale
from core.limits import check_scale

if TYPE_CHECKING:
    import build123d as bd

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep", ".brp")
SHAPE_SUFFIXES = STEP_SUFFIXES + BREP_SUFFIXES + MESH_SUFFIXES
Triangles = tuple[np.ndarray, np.ndarray]  # vertices (n, 3) mm, faces (m, 3) vertex indices


def _check_solid(solid, what: str):
    """Refuse solids that booleans would silently get wrong: invalid or empty."""
    if not solid.is_valid:
        raise InputError(
            f"{what} is not a valid solid (BRepCheck fails); repair it in your CAD program "
            "(e.g. FreeCAD Part > Check geometry / Refine shape)"
        )
    if not solid.volume > 0:
        raise InputError(f"{what} encloses no volume (volume {solid.volume:.3g} mm^3); give a closed solid")
    return solid


def _one_solid(shape, what: str):
    solids = shape.solids() if shape is not None else []
    if len(solids) == 1:
        return solids[0]
    if not solids:
        shells = shape.shells() if shape is not None else []
        faces = shape.faces() if shape is not None else []
        found = f"{len(shells)} shell(s)" if shells else f"{len(faces)} face(s)"
        raise InputError(f"{what} contains no solid (only {found}); export a closed solid, not a surface")
    raise InputError(
        f"{what} contains {len(solids)} solids; give exactly one solid (the global shape to split), "
        "e.g. fuse them first"
    )


def _scaled(solid, scale: float):
    if scale == 1.0:
        return solid
    return solid.scale(scale)


@dataclass
class LoadedShape:
    """The global shape, loaded and checked: what `load_shape` returns.

    solid:          build123d Solid in mm (BRepCheck valid, positive volume; meshes: a closed manifold).
    info:           JSON-able facts for design.json: kind ("step"|"brep"|"mesh"|"builtin"|"object"),
                    source, units, scale, volume (mm^3), bbox_min/bbox_max (mm), faces, load_time (s),
                    mesh (MeshReport dict, meshes only), notes / units_note when they apply.
    triangles:      mesh inputs: the final triangles (vertices (n, 3) mm, faces (m, 3)); the solid has
                    exactly these faces.  None for CAD and built-in shapes.
    full_triangles: mesh inputs: the repaired mesh before simplification (the mesh outputs tile it).
    """

    solid: bd.Solid
    info: dict[str, Any]
    triangles: Triangles | None = None
    full_triangles: Triangles | None = None


def load_shape(
    spec: Any,
    *,
    units: str = "mm",
    mesh_faces: int | None = DEFAULT_MESH_FACES,
    max_hole: float = DEFAULT_MAX_HOLE,
    allow_self_intersection: bool = False,
) -> LoadedShape:
    """The global shape as a LoadedShape (solid in mm, info, a mesh input's triangles).

    spec: a path (STEP/BREP/STL/OBJ/PLY), a built-in shape name (core.shapes: sphere, torus, bowl, box, ...),
    or a build123d/CadQuery/OCP shape holding exactly one solid.  mesh_faces (decimation target, triangles),
    max_hole and allow_self_intersection apply to meshes (core.io.mesh).  Every solid returned is checked:
    BRepCheck and a positive volume, or for meshes a closed, oriented, non-self-intersecting manifold whose
    B-rep volume matches (core.io.mesh), so callers need not check it again.
    """
    t0 = time.perf_counter()
    scale = unit_scale(units)
    info: dict[str, Any] = {"units": units, "scale": scale}
    if isinstance(spec, (str, os.PathLike)):
        text = str(spec)
        if _is_file_spec(text, info):
            mesh = MeshOptions(mesh_faces, max_hole, allow_self_intersection)
            loaded = _load_file(text, units, scale, mesh, info)
        else:
            loaded = LoadedShape(_load_builtin(text), info)
            info.update(kind="builtin", source=text, scale=1.0, units="mm")
    else:
        loaded = LoadedShape(_load_object(spec), info)
        info.update(kind="object", source=f"<{type(spec).__name__}>", scale=1.0, units="mm")
    _describe(loaded, t0)
    return loaded


@dataclass(frozen=True)
class MeshOptions:
    """How a mesh file becomes a solid: decimation target (triangles), largest hole filled, self-crossings."""

    faces: int | None
    max_hole: float
    allow_self_intersection: bool


def _is_file_spec(text: str, info: dict[str, Any]) -> bool:
    """Does `text` name a shape file (True) or a built-in shape (False)?  Refuses folders and missing files."""
    from core.shapes import BUILTIN_SHAPES

    path = Path(text)
    # a path that exists beats a built-in name only when it is a file (a folder "sphere" in the cwd
    # must not hide the built-in sphere); the note says which one was taken
    folder = path.is_dir()
    if folder and text in BUILTIN_SHAPES:
        info["notes"] = [f"{text!r} is both a folder here and a built-in shape; took the built-in shape"]
    elif folder:
        raise InputError(
            f"shape {text!r} is a folder, not a shape file; give a STEP, BREP, STL, OBJ or PLY "
            "file or a built-in shape name"
        )
    suffix = path.suffix.lower()
    if folder or not (suffix in SHAPE_SUFFIXES or path.exists() or os.sep in text):
        return False
    if not path.is_file():
        raise InputError(
            f"shape file {text!r} does not exist; give a STEP, BREP, STL, OBJ or PLY file or a built-in shape name"
        )
    if suffix not in SHAPE_SUFFIXES:
        raise InputError(
            f"unknown shape file type {path.suffix or '(none)'!r} for {text!r}; use one of {', '.join(SHAPE_SUFFIXES)}"
        )
    if os.path.getsize(path) == 0:
        raise InputError(f"shape file {text!r} is empty (0 bytes)")
    return True


def _load_file(text: str, units: str, scale: float, mesh: MeshOptions, info: dict[str, Any]) -> LoadedShape:
    """A checked shape file (mesh, STEP or BREP) whose existence and suffix _is_file_spec checked."""
    info["source"] = str(Path(text))
    if Path(text).suffix.lower() in MESH_SUFFIXES:
        return _load_mesh(text, units, mesh, info)
    kind = "STEP" if Path(text).suffix.lower() in STEP_SUFFIXES else "BREP"
    solid = _read_cad(text, kind)
    if kind == "STEP":
        info["units_note"] = "STEP carries its own unit; read in mm, --units not applied"
        info["scale"] = 1.0
    else:
        solid = _scaled(solid, scale)
    info["kind"] = kind.lower()
    return LoadedShape(_check_solid(solid, f"{kind} file {text!r}"), info)


def _load_mesh(text: str, units: str, mesh: MeshOptions, info: dict[str, Any]) -> LoadedShape:
    prepared = prepare_full_mesh(
        text,
        units=units,
        mesh_faces=mesh.faces,
        max_hole=mesh.max_hole,
        allow_self_intersection=mesh.allow_self_intersection,
    )
    report = prepared.report
    # the size check before OCCT sees the triangles: at 1e10 mm the B-rep conversion itself fails
    span = np.ptp(np.asarray(prepared.full_vertices, dtype=float), axis=0)
    check_scale(float(np.linalg.norm(span)), f"the shape {info['source']}")
    solid = solid_from_prepared(prepared.vertices, prepared.faces, report)
    info.update(kind="mesh", mesh=report.to_dict())
    # measured during the conversion (volume, one face per triangle): 0.2 s on 3k faces
    info.update(volume=report.volume_solid, faces=len(prepared.faces))
    return LoadedShape(solid, info, (prepared.vertices, prepared.faces), (prepared.full_vertices, prepared.full_faces))


def _read_cad(text: str, kind: str) -> bd.Solid:
    """The one solid of a STEP or BREP file (unchecked, in file units)."""
    import build123d as bd

    try:
        with kernel_chatter() as chatter:
            shape = bd.import_step(text) if kind == "STEP" else bd.import_brep(text)
    except Exception as exc:  # OCCT readers raise several types for damaged files
        raise InputError(f"cannot read {text!r} as a {kind} file ({exc}); is it a valid {kind} file?") from None
    if shape is None or not shape.faces():
        from core.io.parts import unreadable_message

        raise InputError(unreadable_message(Path(text), kind, chatter.said()))
    return _one_solid(shape, f"{kind} file {text!r}")


def _load_builtin(text: str) -> bd.Solid:
    from core.shapes import BUILTIN_SHAPES, builtin_shape

    if text not in BUILTIN_SHAPES:
        raise InputError(
            f"{text!r} is neither a shape file nor a built-in shape; built-ins: {', '.join(sorted(BUILTIN_SHAPES))}"
        )
    return _check_solid(_one_solid(builtin_shape(text), f"built-in shape {text!r}"), f"built-in shape {text!r}")


def _load_object(spec: Any) -> bd.Solid:
    from core.io.parts import load_parts

    parts = load_parts([spec])
    if len(parts) != 1:
        raise InputError(f"the {type(spec).__name__} given as the shape holds {len(parts)} solids; give exactly one")
    return _check_solid(parts[0].solid, f"the {type(spec).__name__} given as the shape")


def _describe(loaded: LoadedShape, t0: float) -> None:
    """Scale check, then volume, bounding box, face count and load time into loaded.info."""
    info, solid = loaded.info, loaded.solid
    bb = solid.bounding_box()
    check_scale(float(bb.diagonal), f"the shape {info['source']}")
    vol = info.pop("volume", None)
    n_faces = info.pop("faces", None)
    info.update(
        volume=float(solid.volume) if vol is None else vol,
        bbox_min=list(tuple(bb.min)),
        bbox_max=list(tuple(bb.max)),
        faces=len(solid.faces()) if n_faces is None else n_faces,
        load_time=time.perf_counter() - t0,
    )
