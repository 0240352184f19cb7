"""Write a designed assembly: STEP AP214 (named, coloured solids in part order), IGES, STL, 3MF, JSON.

All lengths are millimetres.  STEP keeps each part's name and colour only when the parts are the
*children* of a build123d Compound (FREECAD.md: a positional list loses them), so `assembly_compound`
builds exactly that.  IGES keeps no names in any reader we tried; it is written for CAM programs that
want it.  Mesh formats (STL, 3MF) are tessellated with a deflection relative to the part size.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from core.colours import part_colour
from core.jsonable import plain

EXPORT_FORMATS = ("step", "iges", "stl", "3mf")


def part_labels(n: int) -> list[str]:
    """Default part names: "part_1" .. "part_n" (1-based, in part order; STEP turns spaces into "_")."""
    return [f"part_{k + 1}" for k in range(n)]


def labelled_parts(
    solids: Sequence, labels: Sequence[str] | None = None, colors: Sequence[tuple[float, float, float]] | None = None
) -> list:
    """Copies of the solids carrying .label and .color (build123d Color), in part order."""
    import build123d as bd

    labels = list(labels) if labels is not None else part_labels(len(solids))
    if len(labels) != len(solids):
        raise ValueError(f"{len(labels)} labels for {len(solids)} parts")
    out = []
    for k, (solid, label) in enumerate(zip(solids, labels)):
        rgb = colors[k] if colors is not None else part_colour(k)
        s = bd.Solid(solid.wrapped) if isinstance(solid, bd.Solid) else solid
        s.label = str(label)
        s.color = bd.Color(*rgb)
        out.append(s)
    return out


def assembly_compound(parts: Sequence, label: str = "coordasm_assembly"):
    """A build123d Compound whose children are the labelled, coloured parts (order kept)."""
    import build123d as bd

    return bd.Compound(children=list(parts), label=label)


def _deflection(parts: Sequence) -> float:
    diag = max(p.bounding_box().diagonal for p in parts)
    return max(1e-3 * diag, 1e-4)


def write_step(parts: Sequence, path: str | Path, label: str = "coordasm_assembly") -> Path:
    """STEP AP214 with one named, coloured solid per part (parts from `labelled_parts`).

    Parts made only of planes (every mesh input's) are written without pcurves: an edge's curve on a
    plane follows from its 3D curve, and OCCT computes it on the fly (readers do too), while writing
    them doubled the file and the time (3.3k faces: 2.9 -> 1.6 s CPU)."""
    import build123d as bd
    from OCP.Interface import Interface_Static

    from core.geometry.topology import planes_only

    path = Path(path)
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    pcurves = not all(planes_only(p) for p in parts)
    if not bd.export_step(assembly_compound(parts, label), str(path), write_pcurves=pcurves):
        raise RuntimeError(f"STEP export to {path} failed")
    return path


def write_iges(parts: Sequence, path: str | Path) -> Path:
    """IGES (B-rep mode, mm) with every part; IGES keeps no part names."""
    from OCP.IGESControl import IGESControl_Writer

    path = Path(path)
    writer = IGESControl_Writer("MM", 1)  # 1 = B-rep solids (faces), not trimmed surfaces only
    for p in parts:
        if not writer.AddShape(p.wrapped):
            raise RuntimeError(f"IGES export: part {getattr(p, 'label', '?')!r} was refused")
    writer.ComputeModel()
    if not writer.Write(str(path)):
        raise RuntimeError(f"IGES export to {path} failed")
    return path


def _safe_name(label: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_" else "_" for c in label.strip())
    return keep or "part"


def write_stl(parts: Sequence, folder: str | Path) -> list[Path]:
    """One binary STL per part, `<label>.stl`, deflection 0.1 % of the largest part's diagonal."""
    import build123d as bd

    folder = Path(folder)
    tol = _deflection(parts)
    out = []
    for p in parts:
        f = folder / f"{_safe_name(p.label)}.stl"
        if not bd.export_stl(p, str(f), tolerance=tol, angular_tolerance=0.2):
            raise RuntimeError(f"STL export of {p.label!r} failed")
        out.append(f)
    return out


def write_3mf(parts: Sequence, folder: str | Path) -> list[Path]:
    """One 3MF per part, `<label>.3mf`, plus `assembly.3mf` with every part (named, coloured)."""
    import build123d as bd

    folder = Path(folder)
    tol = _deflection(parts)
    out = []
    for p in parts:
        f = folder / f"{_safe_name(p.label)}.3mf"
        mesher = bd.Mesher()
        mesher.add_shape(p, linear_deflection=tol, angular_deflection=0.2, part_number=p.label)
        mesher.write(str(f))
        out.append(f)
    mesher = bd.Mesher()
    for p in parts:
        mesher.add_shape(p, linear_deflection=tol, angular_deflection=0.2, part_number=p.label)
    f = folder / "assembly.3mf"
    mesher.write(str(f))
    out.append(f)
    return out


EXPLODE_MAX_DIAGONALS = 10.0  # an exploded view farther apart than this shows nothing more, and huge values overflow


def check_explode(distance: float, parts: Sequence) -> None:
    """--explode must be a finite positive distance of at most EXPLODE_MAX_DIAGONALS x the assembly's diagonal."""
    from core.errors import InputError

    if isinstance(distance, bool) or not isinstance(distance, (int, float, np.floating, np.integer)):
        raise InputError(f"--explode must be a distance in mm, got {distance!r}")
    if not (np.isfinite(distance) and distance > 0):
        raise InputError(f"--explode must be a finite positive distance in mm, got {distance}")
    if parts:
        import build123d as bd

        diag = bd.Compound(children=[bd.Solid(p.wrapped) for p in parts]).bounding_box().diagonal
        if distance > EXPLODE_MAX_DIAGONALS * diag:
            raise InputError(
                f"--explode {distance:g} mm is more than {EXPLODE_MAX_DIAGONALS:g} x the assembly's "
                f"diagonal ({diag:.4g} mm); give at most {EXPLODE_MAX_DIAGONALS * diag:.4g}"
            )


def exploded(parts: Sequence, directions: np.ndarray, distance: float) -> list:
    """Copies of the parts moved along their directions; the longest direction moves `distance` mm.

    Only relative motion matters for the assembly, so the directions are used as given (magnitudes kept).
    """
    from OCP.gp import gp_Trsf, gp_Vec
    from OCP.TopLoc import TopLoc_Location

    d = np.asarray(directions, dtype=float).reshape(len(parts), 3)
    scale = distance / max(float(np.linalg.norm(d, axis=1).max()), 1e-300)
    out = []
    for p, t in zip(parts, d):
        shift = gp_Trsf()
        shift.SetTranslation(gp_Vec(*(scale * t).tolist()))
        # a located view of the same shape: build123d's moved() deep-copies it first (2.6 s for 3.3k faces)
        moved = type(p)(p.wrapped.Moved(TopLoc_Location(shift)))
        moved.label, moved.color = p.label, p.color
        out.append(moved)
    return out


def write_json(record: dict[str, Any], path: str | Path) -> Path:
    """The design record as indented JSON (numpy values converted; NaN/inf refused)."""
    path = Path(path)
    text = json.dumps(record, indent=1, default=plain, allow_nan=False)
    path.write_text(text + "\n")
    return path


def export_assembly(
    parts: Sequence,
    folder: str | Path,
    *,
    formats: Iterable[str] = ("step",),
    directions: np.ndarray | None = None,
    explode: float | None = None,
    record: dict[str, Any] | None = None,
    meshes=None,
) -> dict[str, Any]:
    """Write the labelled parts into `folder` (created) and return {kind: path or [paths]}.

    formats: any of step, iges, stl, 3mf; `assembly.step` is always written.  explode (mm, with directions)
    adds `assembly_exploded.step`.  record adds `design.json`.  meshes: a mesh input's parts at full
    resolution (core.io.mesh_parts.MeshParts), written as STL/3MF instead of tessellating the B-rep.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fmts = [f.strip().lower() for f in formats]
    unknown = [f for f in fmts if f not in EXPORT_FORMATS]
    if unknown:
        from core.errors import InputError

        raise InputError(f"unknown export format(s) {', '.join(unknown)}; choose from {', '.join(EXPORT_FORMATS)}")
    written: dict[str, Any] = {"step": str(write_step(parts, folder / "assembly.step"))}
    if "iges" in fmts:
        written["iges"] = str(write_iges(parts, folder / "assembly.iges"))
    if meshes is not None:
        from core.io.mesh_export import write_mesh_3mf, write_mesh_stl

        tri = list(zip(meshes.vertices, meshes.faces))
        labels = [p.label for p in parts]
        if "stl" in fmts:
            written["stl"] = [str(p) for p in write_mesh_stl(tri, labels, folder)]
        if "3mf" in fmts:
            colors = [tuple(p.color)[:3] for p in parts]
            written["3mf"] = [str(p) for p in write_mesh_3mf(tri, labels, colors, folder)]
    else:
        if "stl" in fmts:
            written["stl"] = [str(p) for p in write_stl(parts, folder)]
        if "3mf" in fmts:
            written["3mf"] = [str(p) for p in write_3mf(parts, folder)]
    if explode is not None and explode > 0:
        if directions is None:
            raise ValueError("an exploded STEP needs the directions")
        written["exploded_step"] = str(
            write_step(
                exploded(parts, directions, explode), folder / "assembly_exploded.step", label="coordasm_exploded"
            )
        )
    if record is not None:
        written["design_json"] = str(write_json(record, folder / "design.json"))
    return written
