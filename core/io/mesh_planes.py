"""Planar faces of triangle-mesh parts, restored from single-precision coordinates before contact detection.

STL stores float32 and 3MF single-precision decimals: every vertex of a part file is off its design
position by up to 2^-24 of the largest coordinate (8e-6 mm at 130 mm).  A planar contact face of the
design arrives as many triangles, each with its own tilted normal: tilts of 1e-6 (large triangles) to 1e-2
(needles) against the exact planes, while the contact test and Algorithm 1 work at 1e-7 to 1e-6.  Here the
planes are found again and the vertices put back on them:

1. *Faces.*  In each part, edge-neighbouring triangles lie in one plane when each one's far vertex is
   within `tolerance` of the other's plane; the connected groups are checked against their least-squares
   plane (every vertex within 2 * tolerance), and a group that bends more (a nearly flat curved patch) is
   grown again from its largest triangle, the plane refitted as the face grows.
2. *Mates.*  Faces of all parts on one plane (either side: the mating faces of two parts) get one common
   least-squares plane, fitted to all their vertices.
3. *Snap.*  Each vertex moves to the nearest point of the planes of the faces it belongs to (one plane:
   projection; an edge of two: the line; a corner: the point), when that is within 8 * tolerance.

A triangle belongs to a face when the face has several triangles or a mate in another part; the triangles
of a curved surface stay singletons and keep their vertices (unless the vertex is on a face).  Lengths mm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FLOAT32_ULPS = 4.0      # tolerance: this many float32 rounding steps (2^-24 relative each) of the largest coordinate
MATE_ANGLE = 1e-4       # rad: faces whose fitted planes differ less than this (and lie within 4 tol) are one plane
SNAP_LIMIT = 8.0        # a vertex moves at most this many tolerances; farther, its planes do not meet there


@dataclass
class PlaneSnap:
    """What snap_planar_faces did (lengths mm)."""

    tolerance: float = 0.0        # coplanarity tolerance used
    faces: int = 0                # planar faces of several triangles or with a mate
    mated_planes: int = 0         # planes shared by faces of two or more parts
    vertices_moved: int = 0
    max_move: float = 0.0
    vertices_kept: int = 0        # on faces whose planes do not meet within SNAP_LIMIT: left as read

    def to_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def float32_tolerance(parts: list[tuple[np.ndarray, np.ndarray]]) -> float:
    """Coplanarity tolerance of parts read from single-precision files, mm."""
    biggest = max(float(np.abs(v).max()) for v, _ in parts)
    return FLOAT32_ULPS * 2.0 ** -24 * biggest


def _fit(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane (unit normal n, offset d with n.x = d) of points (k, 3)."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    n = vt[2]
    return n, float(n @ c)


def _triangle_planes(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per triangle: unit normal (zero for a degenerate one), offset, twice the area."""
    t = v[f]
    cr = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    a2 = np.linalg.norm(cr, axis=1)
    n = np.divide(cr, a2[:, None], out=np.zeros_like(cr), where=a2[:, None] > 0)
    return n, np.einsum("ij,ij->i", n, t[:, 0]), a2


def _edge_pairs(f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Neighbouring triangle pairs (a, b) of a closed manifold and each one's vertex off the shared edge."""
    from core.io.mesh import edge_counts

    e, inv, counts = edge_counts(f)
    m = len(f)
    face_of = np.tile(np.arange(m), 3)
    corner = np.repeat([2, 0, 1], m)  # directed edge k of a triangle runs (k, k+1): the far corner is k+2
    order = np.argsort(inv, kind="stable")
    same = inv[order][1:] == inv[order][:-1]
    i0, i1 = order[:-1][same], order[1:][same]
    return face_of[i0], face_of[i1], f[face_of[i0], corner[i0]], f[face_of[i1], corner[i1]]


def _grow(seed: int, members: set[int], f: np.ndarray, v: np.ndarray, a2: np.ndarray, nbrs: dict[int, list[int]],
          tol: float) -> list[int]:
    """One face grown from `seed` inside `members`: triangles whose vertices are within tol of the plane,
    refitted each time the face doubles."""
    n, d = _fit(v[f[seed]])
    face, seen, queue, refit = [seed], {seed}, [seed], 4
    while queue:
        t = queue.pop()
        for u in nbrs[t]:
            if u in seen or u not in members:
                continue
            seen.add(u)
            if np.all(np.abs(v[f[u]] @ n - d) <= tol):
                face.append(u)
                queue.append(u)
                if len(face) >= refit:
                    n, d = _fit(v[np.unique(f[face])])
                    refit *= 2
    return face


def planar_faces(v: np.ndarray, f: np.ndarray, tol: float) -> list[np.ndarray]:
    """Faces (arrays of triangle indices) of a closed part mesh: coplanar edge-connected triangles."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n, d, a2 = _triangle_planes(v, f)
    a, b, va, vb = _edge_pairs(f)
    # each far vertex against the other triangle's plane: a needle's own plane may be off, so either way
    flat = (np.abs(np.einsum("ij,ij->i", n[a], v[vb]) - d[a]) <= tol) | \
           (np.abs(np.einsum("ij,ij->i", n[b], v[va]) - d[b]) <= tol)
    m = len(f)
    g = coo_matrix((np.ones(int(flat.sum())), (a[flat], b[flat])), shape=(m, m))
    n_comp, label = connected_components(g, directed=False)
    order = np.argsort(label, kind="stable")
    groups = np.split(order, np.flatnonzero(np.diff(label[order])) + 1)
    faces: list[np.ndarray] = []
    nbrs: dict[int, list[int]] | None = None
    for group in groups:
        if len(group) == 1:
            faces.append(group)
            continue
        pts = v[np.unique(f[group])]
        pn, pd = _fit(pts)
        if np.all(np.abs(pts @ pn - pd) <= 2 * tol):
            faces.append(group)
            continue
        if nbrs is None:  # a bent group: grow faces one by one (few triangles go this way)
            nbrs = {}
            for x, y in zip(a.tolist(), b.tolist()):
                nbrs.setdefault(x, []).append(y)
                nbrs.setdefault(y, []).append(x)
        left = set(group.tolist())
        while left:
            seed = max(left, key=lambda t: a2[t])
            face = _grow(seed, left, f, v, a2, nbrs, tol)
            left.difference_update(face)
            faces.append(np.asarray(face))
    return faces


def _mates(planes: list[tuple[np.ndarray, float, float]], tol: float) -> list[list[int]]:
    """Groups of faces (by index into planes: normal, offset, extent mm) on one plane, either side."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    generic = np.array([0.5377, 0.8339, 0.1257]) / np.linalg.norm([0.5377, 0.8339, 0.1257])
    keys = []
    for n, d, _ in planes:
        s = 1.0 if n @ generic >= 0 else -1.0
        keys.append(np.concatenate([s * n / MATE_ANGLE, [s * d / (4 * tol)]]))
    keys = np.asarray(keys)
    pairs = cKDTree(keys).query_pairs(1.0, output_type="ndarray")
    k = len(planes)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k)) if len(pairs) else \
        coo_matrix((k, k))
    _, label = connected_components(g, directed=False)
    order = np.argsort(label, kind="stable")
    return [grp.tolist() for grp in np.split(order, np.flatnonzero(np.diff(label[order])) + 1)]


def snap_planar_faces(parts: list[tuple[np.ndarray, np.ndarray]], tol: float | None = None
                      ) -> tuple[list[tuple[np.ndarray, np.ndarray]], PlaneSnap]:
    """The parts (closed, outward meshes, mm) with their planar faces' vertices back on common planes."""
    tol = float32_tolerance(parts) if tol is None else float(tol)
    report = PlaneSnap(tolerance=tol)
    # faces of every part, with a fitted plane for those whose normal is reliable (several triangles or wide)
    entries: list[tuple[int, np.ndarray]] = []   # (part, triangle indices)
    planes: list[tuple[np.ndarray, float, float]] = []
    for p, (v, f) in enumerate(parts):
        for face in planar_faces(v, f, tol):
            pts = v[np.unique(f[face])]
            extent = float(np.linalg.norm(np.ptp(pts, axis=0)))
            entries.append((p, face))
            planes.append((*_fit(pts), extent))
    # a face's plane is known to about tol / extent rad: only faces that tell their plane can find mates
    reliable = [k for k, (_, _, ext) in enumerate(planes) if ext > 0 and tol / ext < 0.1 * MATE_ANGLE]
    plane_of: dict[int, tuple[np.ndarray, float]] = {}
    for group in _mates([planes[k] for k in reliable], tol):
        members = [reliable[g] for g in group]
        if len(members) == 1:
            continue
        pts = np.vstack([parts[entries[k][0]][0][np.unique(parts[entries[k][0]][1][entries[k][1]])]
                         for k in members])
        n, d = _fit(pts)
        if not np.all(np.abs(pts @ n - d) <= 2 * tol):
            continue  # parallel planes closer than the key cells: leave each face its own plane
        if len({entries[k][0] for k in members}) > 1:
            report.mated_planes += 1
        for k in members:
            plane_of[k] = (n, d)
    out = []
    for p, (v, f) in enumerate(parts):
        rows: list[tuple[int, np.ndarray, float]] = []  # (vertex, normal, offset)
        for k, (q, face) in enumerate(entries):
            if q != p or (len(face) == 1 and k not in plane_of):
                continue
            n, d = plane_of.get(k, planes[k][:2])
            report.faces += 1
            rows.extend((int(x), n, d) for x in np.unique(f[face]))
        out.append((_snapped(v, rows, tol, report), f))
    return out, report


def _snapped(v: np.ndarray, rows: list[tuple[int, np.ndarray, float]], tol: float, report: PlaneSnap) -> np.ndarray:
    """v with each listed vertex moved to the nearest point of all its planes (see the module doc)."""
    v = v.copy()
    by_vertex: dict[int, list[tuple[np.ndarray, float]]] = {}
    for x, n, d in rows:
        by_vertex.setdefault(x, []).append((n, d))
    for x, pl in by_vertex.items():
        N = np.array([n for n, _ in pl])
        D = np.array([d for _, d in pl])
        # the smallest move onto all planes: x0 - N^T (N N^T)^+ (N x0 - D); near-parallel planes count once
        r = N @ v[x] - D
        move = -N.T @ (np.linalg.pinv(N @ N.T, rcond=1e-6) @ r)
        size = float(np.linalg.norm(move))
        if size > SNAP_LIMIT * tol:
            report.vertices_kept += 1
            continue
        if size > 0:
            v[x] = v[x] + move
            report.vertices_moved += 1
            report.max_move = max(report.max_move, size)
    return v
