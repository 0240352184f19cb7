"""The one tessellation of B-rep parts and faces (OCCT's BRepMesh) and the one `PartMesh`.

Used by the finite-motion, tiling, overlap and thickness checks (watertight manifold3d meshes for booleans
and volumes) and by the pictures (coloured, labelled triangles).  Lengths in mm, volumes in mm^3.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import build123d as bd
import manifold3d as mf
import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools
from OCP.IMeshTools import IMeshTools_Parameters
from OCP.TopAbs import TopAbs_REVERSED
from OCP.TopLoc import TopLoc_Location

from core.geometry.topology import planes_only, raw_faces

GREY = (0.7, 0.7, 0.7)


class MeshingError(RuntimeError):
    """A part's tessellation is unusable (a face without triangles, or not a closed 2-manifold)."""


@dataclass(frozen=True)
class PartMesh:
    """One part as triangles (mm).

    vertices (n, 3); triangles (m, 3) indices into vertices, outward-oriented; face_ids (m,) each triangle's
    face index in part.faces() (None when not from a B-rep); manifold: the watertight double-precision
    manifold3d mesh for booleans and volumes (None when not built); color (RGB 0..1) and label for pictures.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    face_ids: np.ndarray | None = None
    manifold: mf.Manifold | None = None
    color: tuple[float, float, float] = GREY
    label: str = ""

    def moved(self, offset) -> "PartMesh":
        """The mesh translated by offset (mm); a manifold is moved with it."""
        off = np.asarray(offset, float)
        m = self.manifold.translate(tuple(off)) if self.manifold is not None else None
        return dataclasses.replace(self, vertices=self.vertices + off, manifold=m)

    @property
    def centroid(self) -> np.ndarray:
        return self.vertices.mean(axis=0)


def triangulate(
    part,
    deflection: float,
    angle: float = 0.2,
    parallel: bool = True,
    strict: bool = False,
    interior_angle: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (n, 3), outward-oriented triangles (m, 3) and, per triangle, the index of its face in
    part.faces() (m,), from an OCCT mesh of the part (a build123d Shape or an OCP TopoDS_Shape).

    deflection: absolute chordal deflection (mm); angle: angular deflection (rad) of the edges and,
    unless interior_angle (rad) is given, of the faces' interiors.  OCCT keeps a face's
    mesh once made, so a later call with a coarser deflection returns the finer one.  Each face carries
    its own copies of shared edge nodes (merge_vertices joins them).  strict: a face without a
    triangulation raises MeshingError (else it is left out)."""
    if not isinstance(part, bd.Shape):
        part = bd.Shape.cast(part)
    # BRepMesh re-examines every face even when each has its mesh already (0.3 s per pass over a
    # 1.3k-face mesh-made part).  A plane's mesh is exact at any deflection, so BRepMesh would keep it:
    # skip it when every face is a meshed plane (on curved faces its own test decides)
    if not (planes_only(part) and BRepTools.Triangulation_s(part.wrapped, deflection, False)):
        BRepMesh_IncrementalMesh(part.wrapped, _mesh_parameters(deflection, angle, parallel, interior_angle))
    # plain Python lists, one numpy conversion at the end: mesh-made parts have thousands of
    # one-triangle faces, where per-face numpy arrays cost more than the nodes themselves
    pts: list[tuple[float, float, float]] = []
    ids: list[tuple[int, int, int]] = []
    owners: list[int] = []
    for index, face in enumerate(raw_faces(part)):
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            if strict:
                raise MeshingError(f"face {index + 1} has no triangulation")
            continue
        # Coord() hands over the three doubles in one call (X(), Y(), Z() were three: a quarter of the
        # time on a rounded part's 50k nodes)
        n = tri.NbNodes()
        base = len(pts) - 1  # OCCT numbers nodes from 1
        if loc.IsIdentity():
            pts.extend(tri.Node(k).Coord() for k in range(1, n + 1))
        else:
            trsf = loc.Transformation()
            pts.extend(tri.Node(k).Transformed(trsf).Coord() for k in range(1, n + 1))
        m = tri.NbTriangles()
        corners = [tri.Triangle(k).Get() for k in range(1, m + 1)]
        if face.Orientation() == TopAbs_REVERSED:
            ids.extend((base + a, base + c, base + b) for a, b, c in corners)
        else:
            ids.extend((base + a, base + b, base + c) for a, b, c in corners)
        owners.extend([index] * m)
    return (
        np.array(pts, dtype=float).reshape(-1, 3),
        np.array(ids, dtype=np.int64).reshape(-1, 3),
        np.array(owners, dtype=np.int64),
    )


def _mesh_parameters(
    deflection: float, angle: float, parallel: bool, interior_angle: float | None
) -> IMeshTools_Parameters:
    """BRepMesh's parameters: those of BRepMesh_IncrementalMesh(shape, deflection, False, angle,
    parallel) (which leaves the interiors' angle to OCCT: 2 * angle), with the faces' interiors at
    interior_angle when given."""
    prm = IMeshTools_Parameters()
    prm.Deflection = deflection
    prm.Angle = angle
    if interior_angle is not None:
        prm.AngleInterior = interior_angle
    prm.Relative = False
    prm.InParallel = parallel
    return prm


def merge_vertices(
    vertices: np.ndarray, triangles: np.ndarray, quantum: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices at one position (equal, or equal after rounding to `quantum` mm) merged into one, so adjacent
    triangles share indices; degenerate triangles dropped.  Returns vertices, triangles and the indices of
    the kept triangles (to carry per-triangle data along)."""
    key = vertices if quantum is None else np.round(vertices / quantum).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    verts, tris = vertices[first], inv.reshape(-1)[triangles]
    keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    return verts, tris[keep], np.flatnonzero(keep)


# rad: the angular deflection inside the faces of rounded parts' meshes (edges keep 0.2, OCCT's interiors
# default to 0.4): there the chordal deflection decides, on the fillet strips 1/6 of the triangles
# (docs/design.md 17.18)
ROUNDED_ANGLE = 1.0


def merged_tessellation(
    part: bd.Shape, deflection: float, parallel: bool = True, interior_angle: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """triangulate() with the faces' copies of shared edge nodes merged (to 1e-4 of the deflection) and
    degenerate triangles dropped: vertices, triangles, face index per triangle."""
    v, t, owner = triangulate(part, deflection, parallel=parallel, interior_angle=interior_angle)
    verts, tris, kept = merge_vertices(v, t, deflection * 1e-4)
    return verts, tris, owner[kept]


def closed_manifold(vertices: np.ndarray, triangles: np.ndarray) -> mf.Manifold:
    """The triangles as a double-precision manifold3d mesh; MeshingError unless a closed oriented 2-manifold."""
    m = mf.Manifold(mf.Mesh64(vert_properties=vertices, tri_verts=triangles.astype(np.uint64)))
    if m.status() != mf.Error.NoError:
        raise MeshingError(f"part mesh is not watertight ({m.status()})")
    return m


def to_manifold(
    part: bd.Shape, deflection: float, parallel: bool = True, interior_angle: float | None = None
) -> PartMesh:
    """A watertight double-precision mesh of the part; MeshingError if the tessellation is not closed.
    parallel: BRepMesh's own threads (not in a forked child: a pool thread's lock, held at fork
    time, is never released there); interior_angle: as triangulate's."""
    verts, tris, owner = merged_tessellation(part, deflection, parallel, interior_angle)
    return PartMesh(verts, tris, owner, closed_manifold(verts, tris))


def mesh_deflection(parts: list[bd.Shape], rel_deflection: float = 1e-3) -> float:
    """The chordal deflection (mm) of part_meshes: rel_deflection of the largest part's diagonal."""
    return rel_deflection * max(p.bounding_box(optimal=False).diagonal for p in parts)


def part_meshes(parts: list[bd.Shape], rel_deflection: float = 1e-3) -> list[PartMesh]:
    """to_manifold for every part with one deflection relative to the largest part's diagonal."""
    deflection = mesh_deflection(parts, rel_deflection)
    return [to_manifold(p, deflection) for p in parts]


def face_triangles(face: bd.Face) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (m, 3) and areas (m,) of the triangles of a fine mesh of one face (1e-3 of its diagonal);
    empty arrays for a face that does not mesh.  For picking points well inside a face.

    The mesh is build123d's Face.tessellate (the same BRepMesh call, so the same triangles), read here
    without one build123d Vector per node: a third of the thin-material check's time on a held node."""
    tol = 1e-3 * max(face.bounding_box().diagonal, 1e-9)
    face.mesh(tol)  # what Face.tessellate(tol) meshes with (angular 0.1)
    loc = TopLoc_Location()
    poly = BRep_Tool.Triangulation_s(face.wrapped, loc)
    if poly is None or poly.NbTriangles() == 0:
        return np.zeros((0, 3)), np.zeros(0)
    trsf = loc.Transformation()
    nodes = (poly.Node(i).Transformed(trsf) for i in range(1, poly.NbNodes() + 1))
    v = np.array([(p.X(), p.Y(), p.Z()) for p in nodes], dtype=float)
    t = np.array([tr.Get() for tr in poly.Triangles()], dtype=np.int64) - 1
    if face.wrapped.Orientation() == TopAbs_REVERSED:  # tessellate's corner order (it decides the centroid's sum)
        t = t[:, [0, 2, 1]]
    area = 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1)
    return v[t].mean(axis=1), area
