"""Load the parts of an assembly: STEP/BREP files and in-memory CAD shapes -> labelled solids.

`load_parts(inputs)` accepts a list whose items are file paths (STEP with one or more solids,
BREP, meshes: STL/OBJ/PLY with one part each or 3MF with one object per part, core.io.mesh_solids) and/or in-memory shapes (build123d Solid/Compound/Part, CadQuery Workplane/Shape/
Assembly, OCP TopoDS_Shape).  Every solid becomes one part, in input order (and, inside a file
or compound, in the order the file lists them).  Labels come from the STEP product names or
build123d/CadQuery labels when there are any, else "part 1".."part K".
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import build123d as bd
import numpy as np
from OCP.TopAbs import TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape

from core.errors import InputError
from core.geometry.mass import volume
from core.io.part_files import check_part_file
from core.io.quiet import kernel_chatter

PART_MESH_SUFFIXES = (".stl", ".obj", ".ply", ".3mf")  # core.io.mesh_solids
STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep", ".brp")
# build123d gives unnamed shapes their type name as label; those are not real names
_DEFAULT_LABELS = {"", "SOLID", "COMPOUND", "COMPSOLID", "SHELL", "FACE", "PART", "NONE"}


@dataclass
class LoadedPart:
    """One part of the assembly.

    label:  the part's name (from the file or shape, else "part N", 1-based).
    solid:  the part as one build123d Solid (model units, mm).
    source: where it came from: the file path, or a description of the in-memory object.
    """

    label: str
    solid: bd.Solid
    source: str


def real_label(label: Any) -> str | None:
    """A solid's name, or None for none or a STEP writer's generic one (SOLID, COMPOUND, ...)."""
    if not isinstance(label, str):
        return None
    s = label.strip()
    return None if s.upper() in _DEFAULT_LABELS else s


def _topods(shape: bd.Shape) -> TopoDS_Shape | None:
    """The OCP shape inside a build123d shape, or None when it is empty."""
    topo = getattr(shape, "_wrapped", None)
    return None if topo is None or topo.IsNull() else topo


def _solids_of_topods(shape: TopoDS_Shape) -> list[bd.Solid]:
    out = []
    exp = TopExp_Explorer(shape, TopAbs_SOLID)
    while exp.More():
        out.append(bd.Solid(TopoDS.Solid_s(exp.Current())))
        exp.Next()
    return out


def _walk_build123d(shape: bd.Shape, inherited: str | None) -> list[tuple[str | None, bd.Solid]]:
    """Solids of a build123d shape with the nearest real label on the way down the tree."""
    label = real_label(getattr(shape, "label", None)) or inherited
    if isinstance(shape, bd.Solid):
        return [(label, shape)]
    children = list(getattr(shape, "children", ()) or ())
    if children:
        out: list[tuple[str | None, bd.Solid]] = []
        for child in children:
            out.extend(_walk_build123d(child, None))
        if out:
            # a compound whose children are unnamed: number them under the compound's name
            if label is not None and all(lab is None for lab, _ in out):
                return _numbered(label, [s for _, s in out])
            return out
    topo = _topods(shape)
    if topo is None:
        return []
    solids = _solids_of_topods(topo)
    return _numbered(label, solids) if label is not None else [(None, s) for s in solids]


def _numbered(label: str, solids: list[bd.Solid]) -> list[tuple[str | None, bd.Solid]]:
    if len(solids) == 1:
        return [(label, solids[0])]
    return [(f"{label} {k + 1}", s) for k, s in enumerate(solids)]


def _walk_cq_assembly(assy: Any, parent_loc: Any) -> list[tuple[str | None, bd.Solid]]:
    loc = parent_loc * assy.loc if parent_loc is not None else assy.loc
    out: list[tuple[str | None, bd.Solid]] = []
    solids = []
    for shp in assy.shapes:
        solids.extend(_solids_of_topods(shp.moved(loc).wrapped))
    if solids:
        out.extend(_numbered(assy.name, solids))
    for child in assy.children:
        out.extend(_walk_cq_assembly(child, loc))
    return out


def _from_object(obj: Any) -> list[tuple[str | None, bd.Solid]]:
    """Solids (with labels where known) of one in-memory CAD object."""
    if isinstance(obj, bd.Shape):
        return _walk_build123d(obj, None)
    if isinstance(obj, TopoDS_Shape):
        return [(None, s) for s in _solids_of_topods(obj)]
    try:
        import cadquery as cq
    except ImportError:  # cadquery is optional for this function
        cq = None
    if cq is not None:
        if isinstance(obj, cq.Assembly):
            return _walk_cq_assembly(obj, None)
        if isinstance(obj, cq.Workplane):
            out = []
            for v in obj.vals():
                if isinstance(v, cq.Shape):
                    out.extend((None, s) for s in _solids_of_topods(v.wrapped))
            return out
        if isinstance(obj, cq.Shape):
            return [(None, s) for s in _solids_of_topods(obj.wrapped)]
    raise InputError(
        f"cannot use an object of type {type(obj).__name__} as a part; pass a STEP/BREP file path or a "
        "build123d, CadQuery or OCP shape"
    )


def unreadable_message(path: Path, kind: str, said: str = "") -> str:
    """The one message for a STEP/BREP file the reader finds nothing in (design and verify say the same);
    said: the reader's own first error (`Chatter.said()`)."""
    return f"cannot read {path}: no shape found in it (damaged, empty, or not a {kind} file); re-export it{said}"


def _from_file(path: Path) -> list[tuple[str | None, bd.Solid]]:
    check_part_file(path)
    suffix = path.suffix.lower()
    if suffix not in STEP_SUFFIXES + BREP_SUFFIXES:
        raise InputError(
            f"unknown file type {path.suffix or '(none)'!r} for {path}; give a STEP (.step/.stp) or BREP (.brep) "
            "file, or meshes (.stl/.obj/.ply one part per file, .3mf one object per part)"
        )
    try:
        with kernel_chatter() as chatter:
            shape = bd.import_step(str(path)) if suffix in STEP_SUFFIXES else bd.import_brep(str(path))
    except (ValueError, RuntimeError, OSError) as exc:
        kind = "STEP" if suffix in STEP_SUFFIXES else "BREP"
        raise InputError(f"cannot read {path} as a {kind} file ({exc}); is it a valid {kind} file?") from None
    if shape is None or _topods(shape) is None or not shape.faces():
        raise InputError(unreadable_message(path, "STEP" if suffix in STEP_SUFFIXES else "BREP", chatter.said()))
    return _walk_build123d(shape, None)


def load_parts(inputs: Iterable[Any] | Any, check_volume: bool = True) -> list[LoadedPart]:
    """Read every input and return one LoadedPart per solid, in order.

    inputs: a list of file paths (str/Path; STEP or BREP) and/or in-memory shapes; a single
    path or shape is accepted too.  Raises InputError for a missing, unreadable or unknown
    file, or an input that holds no solid.  Labels that repeat get " (2)", " (3)" appended.
    check_volume=False skips the closed-solid check (a mass-property pass per part) for callers that
    measure the volumes themselves (core.stability given a PartGeometry).
    """
    if isinstance(inputs, (str, os.PathLike)) or not isinstance(inputs, (list, tuple)):
        inputs = [inputs]
    if len(inputs) == 0:
        raise InputError("no parts given; pass one STEP file with several solids or several part files")
    found: list[tuple[str | None, Any, str]] = []
    meshes: list[int] = []  # entries of `found` that are part meshes: made solids together, below
    for item in inputs:
        if isinstance(item, (str, os.PathLike)):
            path = Path(item)
            if path.suffix.lower() in PART_MESH_SUFFIXES and path.is_file() and os.access(path, os.R_OK):
                from core.io.mesh_solids import read_part_meshes

                for label, v, f, what in read_part_meshes(path):
                    meshes.append(len(found))
                    found.append((label, (v, f, what), str(path)))
                continue
            solids = _from_file(path)
            source = str(path)
            if not solids:
                raise InputError(f"{path} contains no solid; export the parts as closed solids, not surfaces")
        else:
            solids = _from_object(item)
            source = f"<{type(item).__module__}.{type(item).__name__}>"
            if not solids:
                raise InputError(f"the {type(item).__name__} object given as a part contains no solid")
        found.extend((lab, s, source) for lab, s in solids)
    if meshes:  # their planar faces are restored jointly (mating faces of two part files share a plane)
        from core.io.mesh_solids import solids_from_part_meshes

        made = solids_from_part_meshes([found[k][1] for k in meshes])
        for k, solid in zip(meshes, made):
            found[k] = (found[k][0], solid, found[k][2])
    parts: list[LoadedPart] = []
    seen: dict[str, int] = {}
    for k, (lab, solid, source) in enumerate(found):
        name = lab if lab is not None else f"part {k + 1}"
        if name in seen:
            seen[name] += 1
            name = f"{name} ({seen[name]})"
        else:
            seen[name] = 1
        if check_volume:
            _check_volume(solid, k, name, source)
        parts.append(LoadedPart(name, solid, source))
    return parts


def _check_volume(solid: bd.Solid, k: int, name: str, source: str) -> None:
    """A solid with no positive volume is open, inside out or corrupt (seen: a rotated sphere far
    from the origin written to STEP came back with a face of 1000 times the sphere's area)."""
    require_closed(volume(solid), k, name, source)


def require_closed(vol: float, k: int, name: str, source: str) -> None:
    """InputError unless the volume (mm^3) of part k is positive and finite."""
    if not np.isfinite(vol) or vol <= 0:
        raise InputError(
            f"part {k + 1} ({name}, from {source}) is not a valid closed solid (volume {vol:.6g} mm^3); "
            "repair or re-export it"
        )
