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
2. *Common planes.*  Parallel faces of all parts (normals within MATE_ANGLE, either side) get one joint
   least-squares normal, and those on one plane (the mating faces of two parts) one offset too; faces too
   small to tell their normal take a common plane that all their vertices lie on.
3. *Snap.*  Each vertex moves to the nearest point of the planes of the faces it belongs to (one plane:
   projection; an edge of two: the line; a corner: the point), when that is within 8 * tolerance.

A triangle belongs to a face when the face has several triangles or a mate in another part; the triangles
of a curved surface stay singletons and keep their vertices (unless the vertex is on a face).  Lengths mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FLOAT32_ULPS = 4.0  # tolerance: this many float32 rounding steps (2^-24 relative each) of the largest coordinate
MATE_ANGLE = 1e-4  # rad: faces whose fitted planes differ less than this (and lie within 4 tol) are one plane
SNAP_LIMIT = 8.0  # a vertex moves at most this many tolerances; farther, its planes do not meet there


@dataclass
class PlaneSnap:
    """What snap_planar_faces did (lengths mm)."""

    tolerance: float = 0.0  # coplanarity tolerance used
    faces: int = 0  # planar faces of several triangles or with a mate
    mated_planes: int = 0  # planes shared by faces of two or more parts
    vertices_moved: int = 0
    max_move: float = 0.0
    vertices_kept: int = 0  # on faces whose planes do not meet within SNAP_LIMIT: left as read

    def to_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def float32_tolerance(parts: list[tuple[np.ndarray, np.ndarray]]) -> float:
    """Coplanarity tolerance of parts read from single-precision files, mm."""
    biggest = max(float(np.abs(v).max()) for v, _ in parts)
    return FLOAT32_ULPS * 2.0**-24 * biggest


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


def _grow(
    seed: int, members: set[int], f: np.ndarray, v: np.ndarray, a2: np.ndarray, nbrs: dict[int, list[int]], tol: float
) -> list[int]:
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
    flat = (np.abs(np.einsum("ij,ij->i", n[a], v[vb]) - d[a]) <= tol) | (
        np.abs(np.einsum("ij,ij->i", n[b], v[va]) - d[b]) <= tol
    )
    m = len(f)
    g = coo_matrix((np.ones(int(flat.sum())), (a[flat], b[flat])), shape=(m, m))
    _, label = connected_components(g, directed=False)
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


def _groups(keys: np.ndarray, radius: float) -> list[np.ndarray]:
    """Connected groups of keys (rows) closer than radius to one another (Euclidean), as index arrays."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    k = len(keys)
    pairs = cKDTree(keys).query_pairs(radius, output_type="ndarray") if k > 1 else np.zeros((0, 2), int)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    _, label = connected_components(g, directed=False)
    order = np.argsort(label, kind="stable")
    return np.split(order, np.flatnonzero(np.diff(label[order])) + 1)


@dataclass
class _Face:
    part: int
    triangles: np.ndarray
    points: np.ndarray  # its distinct vertices (k, 3)
    normal: np.ndarray  # outward (from the triangles' winding), unit
    offset: float  # normal . x on the plane
    shared: bool = False  # its plane was fitted together with parallel faces or mates

    @property
    def extent(self) -> float:
        return float(np.linalg.norm(np.ptp(self.points, axis=0)))


def _family_normal(faces: list[_Face]) -> np.ndarray:
    """The one normal (up to sign) that fits parallel faces best: the least-squares plane direction of all
    their points, each face about its own centroid (the sum of the faces' scatter matrices)."""
    scatter = sum((q.points - q.points.mean(axis=0)).T @ (q.points - q.points.mean(axis=0)) for q in faces)
    return np.linalg.eigh(scatter)[1][:, 0]


def _common_planes(faces: list[_Face], tol: float, report: PlaneSnap) -> None:
    """Give parallel faces one normal and faces on one plane (mates of two parts) one offset, in place.

    Only faces wide enough to tell their normal (tol / extent below MATE_ANGLE / 2) take part.  A family
    (normals within MATE_ANGLE, either sign) gets the joint least-squares normal; faces of the family whose
    offsets agree within 4 tol get their joint offset.  A face that would then miss its own points by more
    than 2 tol keeps its own plane."""
    wide = [q for q in faces if q.extent > 0 and tol / q.extent < 0.5 * MATE_ANGLE]
    if len(wide) < 2:
        return
    generic = np.array([0.5377, 0.8339, 0.1257]) / np.linalg.norm([0.5377, 0.8339, 0.1257])
    sign = np.array([1.0 if q.normal @ generic >= 0 else -1.0 for q in wide])
    canon = np.array([s * q.normal for s, q in zip(sign, wide)])
    for fam in _groups(canon, MATE_ANGLE):
        if len(fam) < 2:
            continue
        members = [wide[k] for k in fam]
        n = _family_normal(members)
        n = n if n @ canon[fam[0]] >= 0 else -n
        offsets = np.array([n @ q.points.mean(axis=0) for q in members])
        for plane in _groups(offsets[:, None], 4 * tol):
            on = [members[k] for k in plane]
            pts = np.vstack([q.points for q in on])
            d = float(np.mean(pts @ n))
            if np.abs(pts @ n - d).max() > 2 * tol:
                continue
            if len({q.part for q in on}) > 1:
                report.mated_planes += 1
            for q in on:
                s = 1.0 if q.normal @ n >= 0 else -1.0
                q.normal, q.offset, q.shared = s * n, s * d, True


def _adopt(faces: list[_Face], tol: float) -> None:
    """Faces too small to find mates by their normal take a common plane that all their points lie on
    (within 2 tol, normals within 60 degrees): fragments of a cut face next to a tooth, in place."""
    shared = [q for q in faces if q.shared]
    if not shared:
        return
    normals = np.array([q.normal for q in shared])
    offsets = np.array([q.offset for q in shared])
    for q in faces:
        if q.shared:
            continue
        dist = np.abs(q.points @ normals.T - offsets).max(axis=0)
        cos = normals @ q.normal
        fit = np.flatnonzero((dist <= 2 * tol) & (np.abs(cos) > 0.5))
        if len(fit):
            k = fit[np.argmin(dist[fit])]
            s = 1.0 if cos[k] > 0 else -1.0
            q.normal, q.offset, q.shared = s * normals[k], s * offsets[k], True


def snap_planar_faces(
    parts: list[tuple[np.ndarray, np.ndarray]], tol: float | None = None
) -> tuple[list[tuple[np.ndarray, np.ndarray]], PlaneSnap]:
    """The parts (closed, outward meshes, mm) with their planar faces' vertices back on common planes."""
    tol = float32_tolerance(parts) if tol is None else float(tol)
    report = PlaneSnap(tolerance=tol)
    faces: list[_Face] = []
    for p, (v, f) in enumerate(parts):
        tn, _, a2 = _triangle_planes(v, f)
        for tri in planar_faces(v, f, tol):
            pts = v[np.unique(f[tri])]
            n, d = _fit(pts)
            if n @ (tn[tri] * a2[tri, None]).sum(axis=0) < 0:  # orient it like its triangles
                n, d = -n, -d
            faces.append(_Face(p, tri, pts, n, d))
    _common_planes(faces, tol, report)
    _adopt(faces, tol)
    out = []
    for p, (v, f) in enumerate(parts):
        rows: list[tuple[int, np.ndarray, float]] = []  # (vertex, normal, offset)
        for q in faces:
            if q.part != p or (len(q.triangles) == 1 and not q.shared):
                continue  # a lone triangle's vertices already lie on its own plane
            report.faces += 1
            rows.extend((int(x), q.normal, q.offset) for x in np.unique(f[q.triangles]))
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
