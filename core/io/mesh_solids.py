"""Parts given as triangle meshes (STL, OBJ, PLY: one part per file; 3MF: one part per object) -> B-rep solids
with planar faces, so that `verify` (and everything that reads parts) finds their contacts as for STEP parts.

Each mesh is cleaned as a mesh input is (core.io.mesh.repair_mesh: coincident vertices merged, winding made
consistent and outward; an open, non-manifold or several-shell mesh is refused by name, and holes are NOT
filled: a part file with a hole is broken).  The planar faces of all parts are then put back on common
planes (core.io.mesh_planes: STL and 3MF store single precision, which tilts every triangle's normal), and
each part is made one B-rep face per triangle (BRepBuilderAPI_MakeShapeOnMesh); the contact search
(core.contacts) groups coplanar opposite faces by plane clusters, within its tolerances.
(Merging them into B-rep faces with ShapeUpgrade_UnifySameDomain took 5 s per 1.5k-triangle part and gave
invalid solids at the tolerances single-precision files need.)  Lengths mm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.errors import InputError


def _triangles_3mf(path: Path) -> list[tuple[str | None, np.ndarray, np.ndarray]]:
    """(name, vertices, faces) of every mesh object of a 3MF file (lib3mf, as build123d ships it)."""
    import build123d as bd

    mesher = bd.Mesher()
    try:
        reader = mesher.model.QueryReader("3mf")
        reader.ReadFromFile(str(path))
    except Exception as exc:  # lib3mf raises its own ELib3MFException for damaged files
        raise InputError(f"cannot read {path} as a 3MF file ({exc}); is it a valid 3MF file?") from None
    out = []
    it = mesher.model.GetMeshObjects()
    for _ in range(it.Count()):
        it.MoveNext()
        obj = it.GetCurrentMeshObject()
        v = np.array([p.Coordinates[0:3] for p in obj.GetVertices()], dtype=float).reshape(-1, 3)
        f = np.array([t.Indices[0:3] for t in obj.GetTriangleIndices()], dtype=np.int64).reshape(-1, 3)
        out.append((obj.GetName() or None, v, f))
    return out


def mesh_part_triangles(path: Path) -> list[tuple[str | None, np.ndarray, np.ndarray]]:
    """(label or None, vertices, faces) per part in a mesh file, in file order."""
    from core.io.mesh import read_mesh

    if path.suffix.lower() == ".3mf":
        parts = _triangles_3mf(path)
        if not parts:
            raise InputError(f"{path} holds no mesh object; export one object per part")
        return parts
    v, f = read_mesh(str(path))
    return [(path.stem, v, f)]


def repaired_part_mesh(vertices: np.ndarray, faces: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """A part mesh cleaned like an input (no hole filling: a part with a hole is broken), outward, mm;
    InputError if it is not a closed, oriented manifold enclosing a volume."""
    from core.io.mesh import MeshReport, repair_mesh, signed_volume

    report = MeshReport(source=what, units="mm", scale=1.0)
    try:
        v, f = repair_mesh(vertices, faces, report, max_hole=0.0)
    except InputError as exc:
        raise InputError(f"part mesh {what}: {exc}") from None
    if not signed_volume(v, f) > 0:
        raise InputError(f"part mesh {what} encloses no volume; export the part as a closed solid mesh")
    return v, f


def solid_from_part_mesh(vertices: np.ndarray, faces: np.ndarray, what: str):
    """One build123d Solid, one planar face per triangle, from a repaired part mesh (mm); InputError if
    OCCT cannot make a solid of it."""
    from core.io.mesh import mesh_to_solid, signed_volume

    vol = signed_volume(vertices, faces)
    try:
        solid = mesh_to_solid(vertices, faces)
    except RuntimeError as exc:  # mesh_to_solid names the OCCT step that failed
        raise InputError(f"part mesh {what}: {exc}; re-export the part") from None
    if abs(solid.volume - vol) > 1e-6 * vol:
        raise InputError(
            f"part mesh {what}: its B-rep's volume {solid.volume:.6g} mm^3 differs from the mesh's "
            f"{vol:.6g} mm^3; re-export the part"
        )
    return solid


def read_part_meshes(path: Path) -> list[tuple[str | None, np.ndarray, np.ndarray, str]]:
    """(label, vertices, faces, description) of every part of a mesh file, repaired, in file order."""
    parts = mesh_part_triangles(path)
    out = []
    for k, (label, v, f) in enumerate(parts):
        what = f"{path}" if len(parts) == 1 else f"object {k + 1} ({label}) of {path}"
        out.append((label, *repaired_part_mesh(v, f, what), what))
    return out


def solids_from_part_meshes(parts: list[tuple[np.ndarray, np.ndarray, str]]) -> list[object]:
    """The B-rep solids of repaired part meshes (vertices, faces, description), all parts of one assembly:
    their planar faces are first put back on common planes (core.io.mesh_planes)."""
    from core.io.mesh_planes import snap_planar_faces

    snapped, _ = snap_planar_faces([(v, f) for v, f, _ in parts])
    return [solid_from_part_mesh(v, f, what) for (v, f), (_, _, what) in zip(snapped, parts)]
