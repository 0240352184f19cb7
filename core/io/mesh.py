"""Triangle meshes (STL, OBJ, PLY) in: repair what is safe, refuse the rest, decimate, make a B-rep solid.

Scans are rarely clean (docs/design.md section 4.5, "Mesh inputs"): the Stanford bunny has five holes in its
base, OBJ files exported with texture seams repeat every seam vertex, some exporters write duplicate triangles.
What we repair, because the repaired surface is the one the user meant:

* vertices at the same position (relative tolerance 1e-9 of the bounding-box diagonal) are merged,
* triangles that repeat a vertex, duplicate triangles and unreferenced vertices are dropped,
* inconsistent triangle winding is made consistent, and the surface is oriented outward,
* *small* holes are filled: a boundary loop whose own bounding box spans at most `max_hole` (default 30 %)
  of the model's bounding-box diagonal is triangulated in its best-fit plane (ear clipping through
  manifold3d), or by a fan from its centroid when the projection is not a simple polygon but the fan is.

What we refuse, with an InputError naming the defect: an empty file, an open boundary with holes too large
to guess (reported as "open boundary of N edges"), edges shared by more than two triangles, several shells,
and a self-intersecting surface (triangles crossing each other; coplanar overlaps are not detected).

Then the mesh is simplified to about `mesh_faces` triangles (core.io.mesh_simplify: two quadric simplifiers,
less simplification, the full mesh; each candidate closed, uncrossed and within 0.2 % Hausdorff distance) so
that the OCCT booleans of the realization stay fast and reliable (docs/design.md section 8, "Booleans": they
fail silently at 70k faces); the full surface is kept for the mesh outputs (core.io.mesh_parts).  The simplified copy is
converted to one build123d Solid with BRepBuilderAPI_MakeShapeOnMesh (one planar face per triangle, shared
edges).  The solid's volume is checked against the mesh volume.

All lengths are millimetres after the `units` scaling.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from core.errors import InputError
from core.geometry.self_intersection import count_self_intersections
from core.io.mesh_deviation import DEVIATION_LIMIT
from core.io.units import unit_scale

MESH_SUFFIXES = (".stl", ".obj", ".ply")
DEFAULT_MESH_FACES = 5000
MIN_MESH_FACES = 100  # fewer triangles than this no longer keep the shape
DEFAULT_MAX_HOLE = 0.30
MAX_BREP_FACES = 20_000  # the full mesh as the B-rep only up to this (booleans slow down, docs/design.md section 8)


@dataclass
class MeshReport:
    """What was read and what was done to it (lengths in mm, volumes in mm^3, times in s)."""

    source: str
    units: str
    scale: float
    vertices_in: int = 0
    faces_in: int = 0
    merged_vertices: int = 0
    degenerate_faces_removed: int = 0
    duplicate_faces_removed: int = 0
    unreferenced_vertices_removed: int = 0
    winding_flipped_faces: int = 0
    inverted: bool = False
    holes_filled: list[dict[str, Any]] = field(default_factory=list)
    faces_repaired: int = 0
    volume_repaired: float = 0.0
    decimated: bool = False
    target_faces: int = 0
    faces_out: int = 0
    vertices_out: int = 0
    volume_mesh: float = 0.0
    volume_change_decimation: float = 0.0
    volume_solid: float = 0.0
    self_intersections: int = 0
    simplifier: str = ""
    simplify_attempts: list[dict[str, Any]] = field(default_factory=list)
    deviation: dict[str, Any] | None = None
    timings: dict[str, float] = field(default_factory=dict)
    actions: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ----------------------------------------------------------------------------------------------- reading


def read_mesh(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) float64 and triangles (m, 3) int64 of an STL/OBJ/PLY file, in file units."""
    import trimesh

    if not os.path.isfile(path):
        raise InputError(f"mesh file {path!r} does not exist; give the path of an STL, OBJ or PLY file")
    if os.path.getsize(path) == 0:
        raise InputError(f"mesh file {path!r} is empty (0 bytes); export the mesh again")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise InputError(
            f"cannot read mesh file {path!r}: {exc}; check that it is a valid STL, OBJ or PLY file"
        ) from exc
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0 or len(vertices) < 4:
        raise InputError(f"mesh file {path!r} contains no triangles; export the surface as a triangle mesh")
    if not np.all(np.isfinite(vertices)):
        raise InputError(f"mesh file {path!r} has vertices with NaN or infinite coordinates; fix the export")
    return vertices, faces


def _obj_vertex_count(path: str) -> int:
    """Number of `v` records in an OBJ file."""
    with open(path, "rb") as fh:
        return sum(1 for line in fh if line.startswith(b"v "))


# ------------------------------------------------------------------------------------------ edge helpers


def _directed_edges(faces: np.ndarray) -> np.ndarray:
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def edge_counts(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(directed edges (3m, 2), undirected id per directed edge, count of faces per undirected edge)."""
    e = _directed_edges(faces)
    lo, hi = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])
    key = lo * (int(faces.max()) + 1) + hi  # 1-D keys: np.unique(axis=0) is ten times slower
    _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    return e, inv.reshape(-1), counts


def boundary_edge_count(faces: np.ndarray) -> int:
    """Number of edges used by exactly one triangle (0 for a closed surface)."""
    _, _, counts = edge_counts(faces)
    return int(np.sum(counts == 1))


def _face_components(faces: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of triangles sharing an edge: (count, label per face)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(faces)
    _, inv, _ = edge_counts(faces)
    face_of = np.tile(np.arange(m), 3)
    order = np.argsort(inv, kind="stable")
    inv_s, face_s = inv[order], face_of[order]
    same = inv_s[1:] == inv_s[:-1]
    a, b = face_s[:-1][same], face_s[1:][same]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m))
    return connected_components(graph, directed=False)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed enclosed volume (positive for outward-oriented closed surfaces), in units^3."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# ------------------------------------------------------------------------------------------------ repair


def _merge_vertices(vertices: np.ndarray, faces: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, int]:
    grid = np.round(vertices / tol).astype(np.int64)
    key = np.ascontiguousarray(grid).view(np.dtype((np.void, 24))).ravel()
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    merged = len(vertices) - len(first)
    return vertices[first], inv.reshape(-1)[faces], merged


def _drop_unreferenced(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    remap = np.cumsum(used) - 1
    return vertices[used], remap[faces], int(np.sum(~used))


def _fix_winding(faces: np.ndarray) -> tuple[np.ndarray, int]:
    """Make neighbouring triangles traverse their shared edge in opposite directions (BFS per shell)."""
    e, inv, counts = edge_counts(faces)
    m = len(faces)
    face_of = np.tile(np.arange(m), 3)
    order = np.argsort(inv, kind="stable")
    inv_s = inv[order]
    same = inv_s[1:] == inv_s[:-1]
    i0, i1 = order[:-1][same], order[1:][same]
    # a pair of directed edges that run the same way means one of the two faces must flip
    agree = e[i0, 0] == e[i1, 0]
    if not np.any(agree):
        return faces, 0
    from collections import deque

    fa, fb = face_of[i0], face_of[i1]
    adj: list[list[tuple[int, bool]]] = [[] for _ in range(m)]
    for a, b, s in zip(fa.tolist(), fb.tolist(), agree.tolist()):
        adj[a].append((b, s))
        adj[b].append((a, s))
    flip = np.full(m, -1, dtype=np.int8)
    for start in range(m):
        if flip[start] >= 0:
            continue
        flip[start] = 0
        queue = deque([start])
        while queue:
            f = queue.popleft()
            for g, s in adj[f]:
                want = flip[f] ^ int(s)
                if flip[g] < 0:
                    flip[g] = want
                    queue.append(g)
                elif flip[g] != want:
                    raise InputError(
                        "the surface is not orientable (a Moebius-like band): it cannot bound a solid; "
                        "repair the mesh in a mesh editor"
                    )
    out = faces.copy()
    sel = flip == 1
    out[sel] = out[sel][:, ::-1]
    return out, int(sel.sum())


def _boundary_loops(faces: np.ndarray) -> list[list[int]]:
    """Boundary loops as vertex lists following the triangles' boundary edge direction."""
    e, inv, counts = edge_counts(faces)
    b = e[counts[inv] == 1]
    if len(b) == 0:
        return []
    starts, n_out = np.unique(b[:, 0], return_counts=True)
    if np.any(n_out > 1):
        raise InputError(
            f"open boundary of {len(b)} edges that touches itself at {int(np.sum(n_out > 1))} vertices; "
            "holes cannot be filled automatically; close the mesh in a mesh editor"
        )
    nxt = dict(zip(b[:, 0].tolist(), b[:, 1].tolist()))
    seen: set[int] = set()
    loops = []
    for s in nxt:
        if s in seen:
            continue
        loop = [s]
        seen.add(s)
        x = nxt[s]
        while x != s:
            if x in seen or x not in nxt:
                raise InputError(
                    f"open boundary of {len(b)} edges that does not form closed loops; close the mesh in a mesh editor"
                )
            loop.append(x)
            seen.add(x)
            x = nxt[x]
        loops.append(loop)
    return loops


def _fill_loop(vertices: np.ndarray, loop: list[int]) -> tuple[np.ndarray, np.ndarray] | None:
    """Triangles (and at most one new vertex) closing one boundary loop; None if no safe patch exists.

    The patch runs the loop backwards so that it is oriented like the surrounding triangles.
    """
    import manifold3d
    import shapely

    ring = np.asarray(loop[::-1])
    pts = vertices[ring]
    centre = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - centre)
    u, v = vt[0], vt[1]
    uv = np.stack([(pts - centre) @ u, (pts - centre) @ v], axis=1)
    x, y = uv[:, 0], uv[:, 1]
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if area2 < 0:  # make the projected ring counter-clockwise, as the triangulator expects
        uv = uv[:, ::-1]
    if len(ring) == 3:
        return np.zeros((0, 3)), ring.reshape(1, 3)
    poly = shapely.Polygon(uv)
    if poly.is_valid and poly.area > 0:
        tris = np.asarray(manifold3d.triangulate([uv]), dtype=np.int64).reshape(-1, 3)
        if len(tris) == len(ring) - 2:
            return np.zeros((0, 3)), ring[tris]
    # fallback: a fan from the centroid, acceptable only if every fan triangle keeps the orientation
    c2 = uv.mean(axis=0)
    a, b = uv - c2, np.roll(uv, -1, axis=0) - c2
    if np.all(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0):
        new = len(vertices)
        tris = np.stack([np.full(len(ring), new), ring, np.roll(ring, -1)], axis=1)
        return centre.reshape(1, 3), tris
    return None


def _fill_holes(
    vertices: np.ndarray, faces: np.ndarray, max_hole: float, diag: float
) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    loops = _boundary_loops(faces)
    if not loops:
        return vertices, faces, []
    n_edges = sum(len(loop) for loop in loops)
    spans = [float(np.linalg.norm(np.ptp(vertices[loop], axis=0))) for loop in loops]
    too_big = [s for s in spans if s > max_hole * diag]
    if too_big:
        raise InputError(
            f"open boundary of {n_edges} edges in {len(loops)} hole(s); the largest spans "
            f"{100 * max(spans) / diag:.0f} % of the model's size, more than the {100 * max_hole:.0f} % that is "
            "filled automatically; close the mesh in a mesh editor (e.g. MeshLab: Close Holes)"
        )
    filled = []
    new_v, new_f = [vertices], [faces]
    n_v = len(vertices)
    for loop, span in zip(loops, spans):
        patch = _fill_loop(vertices, loop)
        if patch is None:
            raise InputError(
                f"open boundary of {n_edges} edges: a hole of {len(loop)} edges is too twisted to fill "
                "safely; close the mesh in a mesh editor"
            )
        pv, pf = patch
        if len(pv):  # re-index the fan centre after the vertices added so far
            pf = np.where(pf == len(vertices), n_v, pf)
            n_v += len(pv)
        new_v.append(pv)
        new_f.append(pf)
        perimeter = float(np.linalg.norm(np.roll(vertices[loop], -1, axis=0) - vertices[loop], axis=1).sum())
        filled.append({"edges": len(loop), "perimeter_mm": perimeter, "span_mm": span, "triangles": len(pf)})
    return np.concatenate(new_v), np.concatenate(new_f).astype(np.int64), filled


def repair_mesh(
    vertices: np.ndarray, faces: np.ndarray, report: MeshReport, *, max_hole: float = DEFAULT_MAX_HOLE
) -> tuple[np.ndarray, np.ndarray]:
    """The safe repairs listed in the module docstring; InputError for what cannot be repaired."""
    diag = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    if not diag > 0:
        raise InputError(f"mesh {report.source!r} is flat or a single point (bounding-box diagonal 0)")
    vertices, faces, report.merged_vertices = _merge_vertices(vertices, faces, 1e-9 * diag)
    degenerate = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    faces = faces[~degenerate]
    report.degenerate_faces_removed = int(degenerate.sum())
    srt = np.ascontiguousarray(np.sort(faces, axis=1))
    _, first = np.unique(srt.view(np.dtype((np.void, 24))).ravel(), return_index=True)
    report.duplicate_faces_removed = len(faces) - len(first)
    faces = faces[np.sort(first)]
    vertices, faces, report.unreferenced_vertices_removed = _drop_unreferenced(vertices, faces)
    if len(faces) < 4:
        raise InputError(f"mesh {report.source!r} has only {len(faces)} usable triangles; it cannot bound a solid")

    _, _, counts = edge_counts(faces)
    if np.any(counts > 2):
        raise InputError(
            f"non-manifold surface: {int(np.sum(counts > 2))} edges are shared by more than two "
            "triangles; repair the mesh (e.g. separate touching shells) in a mesh editor"
        )
    n_shells, _ = _face_components(faces)
    if n_shells > 1:
        raise InputError(
            f"the mesh has several shells ({n_shells} separate surfaces); give one closed surface "
            "per file (delete or merge the extra pieces in a mesh editor)"
        )
    faces, report.winding_flipped_faces = _fix_winding(faces)
    vertices, faces, report.holes_filled = _fill_holes(vertices, faces, max_hole, diag)
    vol = signed_volume(vertices, faces)
    if vol < 0:
        faces = faces[:, ::-1].copy()
        report.inverted = True
    report.volume_repaired = abs(vol)
    report.faces_repaired = len(faces)
    for name, n in (
        ("merged coincident vertices", report.merged_vertices),
        ("removed degenerate triangles", report.degenerate_faces_removed),
        ("removed duplicate triangles", report.duplicate_faces_removed),
        ("removed unreferenced vertices", report.unreferenced_vertices_removed),
        ("flipped triangles to a consistent winding", report.winding_flipped_faces),
    ):
        if n:
            report.actions.append(f"{name}: {n}")
    if report.holes_filled:
        report.actions.append(
            f"filled {len(report.holes_filled)} hole(s) of "
            f"{sum(h['edges'] for h in report.holes_filled)} boundary edges"
        )
    if report.inverted:
        report.actions.append("turned the surface outward (it was inside out)")
    return vertices, faces


# ----------------------------------------------------------------------------------------------- B-rep


def mesh_to_solid(vertices: np.ndarray, faces: np.ndarray):
    """One build123d Solid bounded by the triangles (closed, outward-oriented input), one face each.
    Not volume-checked here (0.1 s on 3k faces): solid_from_prepared compares it with the mesh's."""
    import build123d as bd
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeShapeOnMesh, BRepBuilderAPI_MakeSolid
    from OCP.gp import gp_Pnt
    from OCP.Poly import Poly_Triangle, Poly_Triangulation
    from OCP.BRep import BRep_Builder
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS_Shell

    tri = Poly_Triangulation(len(vertices), len(faces), False)
    for i, (x, y, z) in enumerate(vertices.tolist(), start=1):
        tri.SetNode(i, gp_Pnt(x, y, z))
    for i, (a, b, c) in enumerate((faces + 1).tolist(), start=1):
        tri.SetTriangle(i, Poly_Triangle(a, b, c))
    maker = BRepBuilderAPI_MakeShapeOnMesh(tri)
    try:
        maker.Build()
    except Exception as exc:  # OCP's Standard_Failure types (StdFail_NotDone, ...) are not RuntimeErrors
        raise RuntimeError(f"BRepBuilderAPI_MakeShapeOnMesh failed: {type(exc).__name__}: {exc}") from None
    if not maker.IsDone():
        raise RuntimeError("BRepBuilderAPI_MakeShapeOnMesh failed on a closed manifold mesh")
    # the maker returns a compound of faces that already share their edges: gather them into one shell
    builder = BRep_Builder()
    shell = TopoDS_Shell()
    builder.MakeShell(shell)
    exp = TopExp_Explorer(maker.Shape(), TopAbs_FACE)
    n_faces = 0
    while exp.More():
        builder.Add(shell, exp.Current())
        n_faces += 1
        exp.Next()
    if n_faces != len(faces):
        raise RuntimeError(f"mesh conversion gave {n_faces} faces for {len(faces)} triangles")
    shell.Closed(True)
    solid_maker = BRepBuilderAPI_MakeSolid(shell)
    if not solid_maker.IsDone():
        raise RuntimeError("BRepBuilderAPI_MakeSolid failed on the mesh shell")
    # orientation is checked on the mesh; the caller's volume check guards the OCCT side
    return bd.Solid(solid_maker.Solid())


# -------------------------------------------------------------------------------------------- pipeline


@dataclass
class PreparedMesh:
    """A mesh file after repair: the full surface (what the mesh outputs tile) and the simplified copy the
    B-rep is made of (the same arrays when nothing was simplified); vertices (n, 3) mm, faces (m, 3)."""

    vertices: np.ndarray
    faces: np.ndarray
    full_vertices: np.ndarray
    full_faces: np.ndarray
    report: MeshReport


def prepare_mesh(
    path: str,
    *,
    units: str = "mm",
    mesh_faces: int | None = DEFAULT_MESH_FACES,
    max_hole: float = DEFAULT_MAX_HOLE,
    check_self_intersection: bool = True,
    allow_self_intersection: bool = False,
) -> tuple[np.ndarray, np.ndarray, MeshReport]:
    """Read, scale to mm, repair, simplify and check a mesh file: (vertices, faces, report) of the
    simplified surface (prepare_full_mesh also gives the full one)."""
    m = prepare_full_mesh(
        path,
        units=units,
        mesh_faces=mesh_faces,
        max_hole=max_hole,
        check_self_intersection=check_self_intersection,
        allow_self_intersection=allow_self_intersection,
    )
    return m.vertices, m.faces, m.report


def prepare_full_mesh(
    path: str,
    *,
    units: str = "mm",
    mesh_faces: int | None = DEFAULT_MESH_FACES,
    max_hole: float = DEFAULT_MAX_HOLE,
    check_self_intersection: bool = True,
    allow_self_intersection: bool = False,
) -> PreparedMesh:
    """Read, scale to mm, repair, check and simplify a mesh file (core.io.mesh_simplify)."""
    scale = unit_scale(units)
    report = MeshReport(source=str(path), units=units, scale=scale)
    t0 = time.perf_counter()
    vertices, faces = read_mesh(path)
    vertices = vertices * scale
    report.vertices_in, report.faces_in = len(vertices), len(faces)
    dropped_on_read = 0
    if str(path).lower().endswith(".obj"):
        # trimesh's OBJ reader silently drops vertices no face uses: count them for the report
        report.vertices_in = _obj_vertex_count(path)
        dropped_on_read = max(report.vertices_in - len(vertices), 0)
    t1 = time.perf_counter()
    vertices, faces = repair_mesh(vertices, faces, report, max_hole=max_hole)
    if dropped_on_read:
        report.unreferenced_vertices_removed += dropped_on_read
        report.actions = [a for a in report.actions if not a.startswith("removed unreferenced")]
        report.actions.insert(0, f"removed unreferenced vertices: {report.unreferenced_vertices_removed}")
    if mesh_faces is not None and mesh_faces < MIN_MESH_FACES:
        raise InputError(
            f"mesh_faces={mesh_faces} is too small to keep the shape; use at least {MIN_MESH_FACES} "
            f"(default {DEFAULT_MESH_FACES})"
        )
    if not signed_volume(vertices, faces) > 0:
        raise InputError(f"mesh {report.source!r} encloses no volume after repair; it cannot be a solid")
    t2 = time.perf_counter()
    if check_self_intersection:
        # the user's own surface: its crossings are a defect of the input, not of a simplification
        _check_crossings(vertices, faces, report, allow_self_intersection)
    t3 = time.perf_counter()
    full_v, full_f = vertices, faces
    if mesh_faces is not None and len(faces) > mesh_faces:
        vertices, faces = _simplify(
            vertices, faces, int(mesh_faces), report, check_self_intersection and not report.self_intersections
        )
    if not report.decimated:  # the user's own triangles become the B-rep: its slivers go as a candidate's do
        vertices, faces = _without_slivers(vertices, faces, report)
    t4 = time.perf_counter()
    report.volume_mesh = signed_volume(vertices, faces)  # of the surface the B-rep is made of
    report.faces_out, report.vertices_out = len(faces), len(vertices)
    report.timings.update({"read": t1 - t0, "repair": t2 - t1, "self_intersection": t3 - t2, "decimate": t4 - t3})
    return PreparedMesh(vertices, faces, full_v, full_f, report)


def _check_crossings(vertices: np.ndarray, faces: np.ndarray, report: MeshReport, allow: bool) -> None:
    """Refuse (or, when allowed, note) triangles of the surface that cross each other."""
    n, where = count_self_intersections(vertices, faces)
    report.self_intersections = n
    if not n:
        return
    at = ", ".join(f"{x:.3g}" for x in where)
    if not allow:
        raise InputError(
            f"self-intersecting surface: {n} triangle pair(s) cross each other, e.g. near ({at}) mm; "
            "repair the mesh in a mesh editor (or accept the risk with --allow-self-intersection)"
        )
    report.actions.append(
        f"kept {n} crossing triangle pair(s) near ({at}) mm as asked; cuts through that region may fail"
    )


def _simplify(
    vertices: np.ndarray, faces: np.ndarray, target: int, report: MeshReport, check: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The simplified surface for the B-rep, with the fallbacks of core.io.mesh_simplify, reported."""
    from core.io.mesh_simplify import simplify_closed

    s = simplify_closed(vertices, faces, target, check_self_intersection=check, max_target=MAX_BREP_FACES)
    if s.method == "full mesh" and len(faces) > MAX_BREP_FACES:
        why = "; ".join(f"{a['method']} at {a['target']}: {a['refused']}" for a in s.attempts if "refused" in a)
        raise InputError(
            f"mesh {report.source!r}: no simplification kept the surface closed ({why}), and its "
            f"{len(faces)} triangles are too many for the B-rep path (at most {MAX_BREP_FACES}); "
            "simplify it in a mesh editor"
        )
    report.simplifier, report.simplify_attempts = s.method, s.attempts
    report.deviation = {**s.deviation.to_dict(), "reason": s.reason} if s.deviation is not None else None
    if s.method == "full mesh":
        report.actions.append(f"kept all {len(faces)} triangles for the B-rep: {s.reason}")
        return vertices, faces
    report.decimated, report.target_faces = True, int(s.target)
    report.volume_change_decimation = (
        signed_volume(s.vertices, s.faces) - report.volume_repaired
    ) / report.volume_repaired
    report.actions.append(
        f"decimated {len(faces)} -> {len(s.faces)} triangles with {s.method} (Hausdorff deviation "
        f"{100 * s.deviation.share:.3f} % of the diagonal, volume change "
        f"{100 * report.volume_change_decimation:+.2f} %; {s.reason})"
    )
    if s.deviation.share > DEVIATION_LIMIT:
        report.actions.append(
            f"warning: the STEP's surface deviates {100 * s.deviation.share:.3f} % from the mesh, "
            f"more than {100 * DEVIATION_LIMIT:.1f} % (the mesh outputs are at full resolution)"
        )
    return s.vertices, s.faces


def _without_slivers(vertices: np.ndarray, faces: np.ndarray, report: MeshReport) -> tuple[np.ndarray, np.ndarray]:
    """The surface with its sliver triangles collapsed or flipped away (core.io.mesh_clean), reported."""
    from core.io.mesh_clean import clean_for_brep

    v, f, cleaned = clean_for_brep(vertices, faces)
    if cleaned.slivers:
        report.actions.append(
            f"removed {cleaned.slivers - cleaned.left} sliver triangle(s) for the B-rep "
            f"({cleaned.collapsed} edges collapsed, {cleaned.flipped} flipped)"
        )
    return v, f


def load_mesh(
    path: str,
    *,
    units: str = "mm",
    mesh_faces: int | None = DEFAULT_MESH_FACES,
    max_hole: float = DEFAULT_MAX_HOLE,
    allow_self_intersection: bool = False,
):
    """A mesh file as one build123d Solid in mm, and the MeshReport of what was done.

    units: the file's length unit (mm, cm, m, in); mesh_faces: decimation target (None keeps every triangle);
    max_hole: largest hole filled, as a fraction of the bbox diagonal; allow_self_intersection: keep going
    (with a note in the report) when triangles cross each other instead of refusing the mesh.
    """
    vertices, faces, report = prepare_mesh(
        path, units=units, mesh_faces=mesh_faces, max_hole=max_hole, allow_self_intersection=allow_self_intersection
    )
    return solid_from_prepared(vertices, faces, report), report


def solid_from_prepared(vertices: np.ndarray, faces: np.ndarray, report: MeshReport):
    """The B-rep solid of a mesh from `prepare_mesh`, volume-checked; fills the report's convert time."""
    t0 = time.perf_counter()
    try:
        solid = mesh_to_solid(vertices, faces)
    except RuntimeError as exc:  # OCCT refused the triangles (degenerate ones are skipped, leaving gaps)
        raise InputError(
            f"mesh {report.source!r} cannot be made a B-rep solid ({exc}); remove degenerate "
            "triangles in a mesh editor or change --mesh-faces"
        ) from None
    report.volume_solid = float(solid.volume)
    report.timings["convert"] = time.perf_counter() - t0
    rel = abs(report.volume_solid - report.volume_mesh) / report.volume_mesh
    if rel > 1e-6:  # also catches a solid that OCCT turned inside out (negative volume)
        raise RuntimeError(
            f"B-rep volume {report.volume_solid:.6g} differs from mesh volume "
            f"{report.volume_mesh:.6g} (relative {rel:.2e})"
        )
    report.timings["total"] = sum(report.timings.values())
    return solid
