"""The global shape to split: a file (STEP, BREP, STL, OBJ, PLY), a built-in name, or an in-memory solid.

`load_shape(spec)` returns (build123d Solid in mm, info dict).  Exactly one solid is required: a file with
several solids, a shell or only faces is refused with an InputError naming what was found.

Units: STEP files carry their own unit and OCCT reads them in millimetres, so `units` does not apply to
them; BREP and mesh files carry none, and `units` (mm, cm, m, in) says what one file unit is.  Built-in
shapes are in millimetres.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from core.errors import InputError
from core.io.mesh import DEFAULT_MAX_FACES, DEFAULT_MAX_HOLE, MESH_SUFFIXES, prepare_full_mesh, solid_from_prepared
from core.io.quiet import kernel_stdout_to_stderr
from core.io.units import unit_scale
from core.limits import check_scale

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep", ".brp")
SHAPE_SUFFIXES = STEP_SUFFIXES + BREP_SUFFIXES + MESH_SUFFIXES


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


def load_shape(
    spec: Any,
    *,
    units: str = "mm",
    max_faces: int | None = DEFAULT_MAX_FACES,
    max_hole: float = DEFAULT_MAX_HOLE,
    allow_self_intersection: bool = False,
    keep_mesh: bool = False,
):
    """The global shape as (build123d Solid in mm, info dict).

    spec: a path (STEP/BREP/STL/OBJ/PLY), a built-in shape name (core.shapes: sphere, torus, bowl, box, ...),
    or a build123d/CadQuery/OCP shape holding exactly one solid.  Mesh options are passed to
    core.io.mesh.load_mesh.  info: {"kind": "step"|"brep"|"mesh"|"builtin"|"object", "source", "units",
    "scale", "volume", "bbox_min", "bbox_max", "faces", "load_time", "mesh" (MeshReport dict, meshes only)}.
    Every solid returned is checked: BRepCheck and a positive volume, or for meshes a closed, oriented,
    non-self-intersecting manifold whose B-rep volume matches (core.io.mesh), so callers need not
    check it again.
    keep_mesh: for mesh inputs also put the final triangles, (vertices (n, 3) mm, faces (m, 3)), under
    info["triangles"] (not JSON: pop it before writing the info); the solid has exactly these faces.  The
    repaired mesh before simplification goes under info["full_triangles"] (the mesh outputs tile it).
    """
    import build123d as bd

    t0 = time.perf_counter()
    scale = unit_scale(units)
    info: dict[str, Any] = {"units": units, "scale": scale}
    known = None
    if isinstance(spec, (str, os.PathLike)):
        text = str(spec)
        path = Path(text)
        suffix = path.suffix.lower()
        from core.shapes import BUILTIN_SHAPES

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
        if not folder and (suffix in SHAPE_SUFFIXES or path.exists() or os.sep in text):
            if not path.is_file():
                raise InputError(
                    f"shape file {text!r} does not exist; give a STEP, BREP, STL, OBJ or PLY file "
                    "or a built-in shape name"
                )
            if suffix not in SHAPE_SUFFIXES:
                raise InputError(
                    f"unknown shape file type {path.suffix or '(none)'!r} for {text!r}; use one of "
                    f"{', '.join(SHAPE_SUFFIXES)}"
                )
            if os.path.getsize(path) == 0:
                raise InputError(f"shape file {text!r} is empty (0 bytes)")
            info["source"] = str(path)
            if suffix in MESH_SUFFIXES:
                prepared = prepare_full_mesh(
                    text,
                    units=units,
                    max_faces=max_faces,
                    max_hole=max_hole,
                    allow_self_intersection=allow_self_intersection,
                )
                vertices, faces, report = prepared.vertices, prepared.faces, prepared.report
                solid = solid_from_prepared(vertices, faces, report)
                # measured during the conversion (volume, one face per triangle): 0.2 s on 3k faces
                known = (report.volume_solid, len(faces))
                info.update(kind="mesh", mesh=report.to_dict())
                if keep_mesh:
                    info["triangles"] = (vertices, faces)
                    info["full_triangles"] = (prepared.full_vertices, prepared.full_faces)
            else:
                kind = "STEP" if suffix in STEP_SUFFIXES else "BREP"
                try:
                    with kernel_stdout_to_stderr():
                        shape = bd.import_step(text) if kind == "STEP" else bd.import_brep(text)
                except Exception as exc:  # OCCT readers raise several types for damaged files
                    raise InputError(
                        f"cannot read {text!r} as a {kind} file ({exc}); is it a valid {kind} file?"
                    ) from None
                if shape is None or not shape.faces():
                    from core.io.parts import unreadable_message

                    raise InputError(unreadable_message(path, kind))
                solid = _one_solid(shape, f"{kind} file {text!r}")
                if kind == "STEP":
                    info["units_note"] = "STEP carries its own unit; read in mm, --units not applied"
                    info["scale"] = 1.0
                else:
                    solid = _scaled(solid, scale)
                solid = _check_solid(solid, f"{kind} file {text!r}")
                info["kind"] = kind.lower()
        else:
            from core.shapes import builtin_shape

            if text not in BUILTIN_SHAPES:
                raise InputError(
                    f"{text!r} is neither a shape file nor a built-in shape; built-ins: "
                    f"{', '.join(sorted(BUILTIN_SHAPES))}"
                )
            solid = _check_solid(
                _one_solid(builtin_shape(text), f"built-in shape {text!r}"), f"built-in shape {text!r}"
            )
            info.update(kind="builtin", source=text, scale=1.0, units="mm")
    else:
        from core.io.parts import load_parts

        parts = load_parts([spec])
        if len(parts) != 1:
            raise InputError(
                f"the {type(spec).__name__} given as the shape holds {len(parts)} solids; give exactly one"
            )
        solid = _check_solid(parts[0].solid, f"the {type(spec).__name__} given as the shape")
        info.update(kind="object", source=f"<{type(spec).__name__}>", scale=1.0, units="mm")
    bb = solid.bounding_box()
    check_scale(float(bb.diagonal), f"the shape {info['source']}")
    vol, n_faces = known if known is not None else (float(solid.volume), len(solid.faces()))
    info.update(
        volume=vol,
        bbox_min=list(tuple(bb.min)),
        bbox_max=list(tuple(bb.max)),
        faces=n_faces,
        load_time=time.perf_counter() - t0,
    )
    return solid, info
