"""ShapeProbe: fast point queries on a closed triangle mesh (inside?, signed distance, rays).

Built from (vertices, faces) or from a build123d Solid (tessellated).  All queries are
vectorized numpy; a KD-tree over sample points on the triangles finds candidate triangles,
the exact point-triangle distance is taken over those candidates, and the sign comes from
the pseudo-normal of the feature (face, edge or vertex) the closest point lies on, which is
right at convex and reflex edges and vertices of a closed mesh even when only one of the
triangles meeting there is among the candidates (a single triangle normal was not: long
sliver triangles of revolved and fused surfaces gave wrong signs 10 mm deep inside).

Conventions: lengths in model units (mm); signed_distance < 0 inside, > 0 outside.
The sign is approximate for points closer than the tessellation tolerance to the surface;
callers that need "well inside" ask for signed_distance <= -margin with a margin larger than that.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from core.errors import InputError


def _closest_points_on_triangles(
    p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Closest point on triangle (a, b, c) to p; all (N, 3) arrays (Ericson, Real-Time Collision Detection 5.1.5),
    and the feature it lies on (N,): 0 face, 1 edge ab, 2 edge bc, 3 edge ca, 4 vertex a, 5 vertex b, 6 vertex c."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    denom = np.where(np.abs(denom) < 1e-300, 1e-300, denom)
    v = vb / denom
    w = vc / denom
    out = a + ab * v[:, None] + ac * w[:, None]  # face region by default
    feature = np.zeros(len(p), dtype=np.int8)

    def put(mask, value, code):
        nonlocal out
        if np.any(mask):
            out[mask] = value[mask]
            feature[mask] = code

    with np.errstate(divide="ignore", invalid="ignore"):
        # edge regions (assign before vertex regions so vertices win)
        m_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        t_bc = np.clip((d4 - d3) / np.where((d4 - d3) + (d5 - d6) == 0, 1, (d4 - d3) + (d5 - d6)), 0, 1)
        put(m_bc, b + (c - b) * t_bc[:, None], 2)
        m_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t_ac = np.clip(d2 / np.where(d2 - d6 == 0, 1, d2 - d6), 0, 1)
        put(m_ac, a + ac * t_ac[:, None], 3)
        m_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t_ab = np.clip(d1 / np.where(d1 - d3 == 0, 1, d1 - d3), 0, 1)
        put(m_ab, a + ab * t_ab[:, None], 1)
    put((d6 >= 0) & (d5 <= d6), c, 6)
    put((d3 >= 0) & (d4 <= d3), b, 5)
    put((d1 <= 0) & (d2 <= 0), a, 4)
    return out, feature


class ShapeProbe:
    """Point queries on a closed, consistently oriented triangle mesh (outward normals).

    vertices: (nv, 3) float, mm.  faces: (nf, 3) int.
    """

    def __init__(self, vertices, faces, k_candidates: int = 8) -> None:
        v = np.asarray(vertices, dtype=float).reshape(-1, 3)
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        if len(v) < 4 or len(f) < 4:
            raise InputError(
                f"the shape's mesh is empty or degenerate ({len(v)} vertices, {len(f)} triangles); give a closed solid"
            )
        if not np.all(np.isfinite(v)):
            raise InputError("the shape's mesh has NaN or infinite vertex coordinates")
        if f.min() < 0 or f.max() >= len(v):
            raise InputError("the shape's mesh has triangle indices outside its vertex list")
        # weld coincident vertices (a B-rep tessellation repeats them along every face boundary)
        span = max(float(np.ptp(v, axis=0).max()), 1e-300)
        key = np.round((v - v.min(axis=0)) / (1e-9 * span)).astype(np.int64)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        v = v[first]
        f = inverse.reshape(-1)[f]
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])]
        tri = v[f]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area2 = np.linalg.norm(cross, axis=1)
        keep = area2 > 1e-14 * max(float(np.ptp(v, axis=0).max()) ** 2, 1e-300)
        f, tri, cross, area2 = f[keep], tri[keep], cross[keep], area2[keep]
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        _, uses = np.unique(edges, axis=0, return_counts=True)
        open_edges = int(np.sum(uses == 1))
        if open_edges:
            raise InputError(
                f"the shape's mesh is not closed ({open_edges} boundary edges): inside and outside are "
                "undefined; close its holes first (e.g. the mesh repair of `coordasm design`)"
            )
        vol6 = float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum())
        if vol6 < 0:  # inward-oriented mesh: flip so normals point out
            f = f[:, [0, 2, 1]]
            tri = v[f]
            cross = -cross
            vol6 = -vol6
        if vol6 <= 0:
            raise InputError("the shape encloses no volume; give a closed solid")
        self.vertices = v
        self.faces = f
        self._tri = tri
        self._normals = cross / area2[:, None]
        self._pseudo = self._pseudo_normals(v, f, self._normals)
        self.volume = vol6 / 6.0
        # volume centroid: sum of tetra (origin, a, b, c) centroids weighted by signed volume
        tv = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
        self.centroid = (tv[:, None] * (tri.sum(axis=1) / 4.0)).sum(axis=0) / self.volume
        self.bbox_min = v.min(axis=0)
        self.bbox_max = v.max(axis=0)
        self.diagonal = float(np.linalg.norm(self.bbox_max - self.bbox_min))
        # convexity defect: how far any triangle's neighbour across an edge rises above its plane (mm);
        # 0 for a convex mesh.  Callers may use that a convex combination of points inside stays inside.
        self.convexity_defect = self._convexity_defect()
        self.convex = self.convexity_defect <= 1e-4 * self.diagonal
        self._build_tree()
        self._k = int(k_candidates)

    # ----------------------------------------------------------------- construction
    @staticmethod
    def _pseudo_normals(v: np.ndarray, f: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """(nf, 7, 3) unit normals per triangle feature, in the feature order of _closest_points_on_triangles:
        the face normal, the 3 edge normals (sum of the normals of the triangles on the edge) and the
        3 vertex normals (angle-weighted).  The sign of (p - q) . pseudo-normal at the closest point q is
        right for every point off a closed mesh (Baerentzen & Aanaes 2005), whichever nearest triangle
        reports q; a single triangle normal is not, at sharp edges."""
        nf = len(f)
        edges = np.sort(np.stack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
        _, edge_id = np.unique(edges, axis=0, return_inverse=True)
        edge_id = edge_id.reshape(-1)
        edge_sum = np.zeros((edge_id.max() + 1, 3))
        np.add.at(edge_sum, edge_id, np.repeat(normals, 3, axis=0))
        corner = v[f]  # (nf, 3, 3)
        e1 = np.roll(corner, -1, axis=1) - corner
        e2 = np.roll(corner, 1, axis=1) - corner
        cosang = np.einsum("tkd,tkd->tk", e1, e2) / np.maximum(
            np.linalg.norm(e1, axis=2) * np.linalg.norm(e2, axis=2), 1e-300
        )
        angle = np.arccos(np.clip(cosang, -1.0, 1.0))  # (nf, 3) interior angle at each corner
        vert_sum = np.zeros((len(v), 3))
        np.add.at(vert_sum, f.reshape(-1), (angle[:, :, None] * normals[:, None, :]).reshape(-1, 3))
        out = np.concatenate([normals[:, None, :], edge_sum[edge_id].reshape(nf, 3, 3), vert_sum[f]], axis=1)
        norm = np.linalg.norm(out, axis=2, keepdims=True)
        # a feature whose normals cancel (a fold of zero thickness) keeps its triangle's own normal
        return np.where(norm > 1e-12, out / np.maximum(norm, 1e-300), normals[:, None, :])

    def _build_tree(self) -> None:
        """Sample points on every triangle (spacing <= half a voxel) and label a coarse voxel grid.

        Voxels holding no sample (and none in their 26 neighbours) are "far" from the surface;
        a flood fill from the grid border labels far voxels outside, the rest inside.  Far points
        then get their sign from the grid without a KD-tree search (deep points are the slow ones).
        """
        tri = self._tri
        self._cell = self.diagonal / 40.0
        edges = np.linalg.norm(tri[:, [1, 2, 0]] - tri, axis=2)
        longest = edges.max(axis=1)
        # samples at spacing <= half a voxel (vertices, centroids, subdivisions of longer triangles):
        # they give the candidate triangles and mark the voxels the surface passes through
        level = np.clip(np.ceil(longest / self._cell).astype(int), 1, 64)
        self._h = float(0.6 * (longest / level).max())  # surface point -> nearest sample (conservative)
        self._h_occ = self._h
        pts, owner = self._subdivide(tri, level)
        flat = self.faces.reshape(-1)
        first = np.full(len(self.vertices), -1)
        first[flat[::-1]] = np.repeat(np.arange(len(self.faces)), 3)[::-1]
        used = first >= 0
        pts.append(self.vertices[used])
        owner.append(first[used])
        self._samples = np.vstack(pts)
        self._sample_owner = np.concatenate(owner)
        self._tree = cKDTree(self._samples)
        # voxel labels
        from scipy import ndimage

        g = self._cell
        self._grid_origin = self.bbox_min - 2 * g
        shape = np.ceil((self.bbox_max - self.bbox_min) / g).astype(int) + 5
        occ = np.zeros(shape, dtype=bool)
        ijk = np.floor((self._samples - self._grid_origin) / g).astype(int)
        occ[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = True
        near = ndimage.binary_dilation(occ, structure=np.ones((3, 3, 3), dtype=bool))
        labels, _ = ndimage.label(~near)
        border = np.unique(
            np.concatenate(
                [
                    labels[0].ravel(),
                    labels[-1].ravel(),
                    labels[:, 0].ravel(),
                    labels[:, -1].ravel(),
                    labels[:, :, 0].ravel(),
                    labels[:, :, -1].ravel(),
                ]
            )
        )
        outside = np.isin(labels, border[border > 0])
        # -1 inside-far, +1 outside-far, 0 near the surface
        self._grid = np.where(near, 0, np.where(outside, 1, -1)).astype(np.int8)
        # distance (mm) from each voxel centre to the nearest voxel centre holding a sample
        self._edt = ndimage.distance_transform_edt(~occ) * g
        # a point in voxel c has its nearest sample within [edt - SLOP, edt + SLOP], SLOP = sqrt(3) g
        self._slop = np.sqrt(3.0) * g

    def _convexity_defect(self) -> float:
        f = self.faces
        edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        opposite = np.concatenate([f[:, 2], f[:, 0], f[:, 1]])
        tri_of = np.tile(np.arange(len(f)), 3)
        key = np.sort(edges, axis=1)
        order = np.lexsort((key[:, 1], key[:, 0]))
        key, opposite, tri_of = key[order], opposite[order], tri_of[order]
        same = np.all(key[1:] == key[:-1], axis=1)
        a = np.nonzero(same)[0]  # edge a and a + 1 are the two sides of one mesh edge
        if len(a) == 0:
            return float("inf")
        p_a, p_b = self.vertices[opposite[a + 1]], self.vertices[opposite[a]]
        base_a, base_b = self._tri[tri_of[a], 0], self._tri[tri_of[a + 1], 0]
        rise_a = np.einsum("ij,ij->i", p_a - base_a, self._normals[tri_of[a]])
        rise_b = np.einsum("ij,ij->i", p_b - base_b, self._normals[tri_of[a + 1]])
        return float(max(rise_a.max(), rise_b.max(), 0.0))

    @staticmethod
    def _subdivide(tri: np.ndarray, level: np.ndarray) -> tuple[list, list]:
        """Barycentric grid points (level per triangle; level 1 = centroid only) and their triangle ids."""
        pts, owner = [], []
        for lev in np.unique(level):
            sel = np.nonzero(level == lev)[0]
            if lev == 1:
                bary = np.array([(1 / 3, 1 / 3, 1 / 3)])
            else:
                ij = [(i, j) for i in range(lev + 1) for j in range(lev + 1 - i)]
                bary = np.array([(1 - (i + j) / lev, i / lev, j / lev) for i, j in ij] + [(1 / 3, 1 / 3, 1 / 3)])
            pts.append(np.einsum("sk,tkd->tsd", bary, tri[sel]).reshape(-1, 3))
            owner.append(np.repeat(sel, len(bary)))
        return pts, owner

    def _voxel(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(label, edt) per point: label -1/0/+1 as in _grid (+1 outside the grid), edt in mm (inf outside)."""
        ijk = np.floor((p - self._grid_origin) / self._cell).astype(int)
        inb = np.all((ijk >= 0) & (ijk < np.array(self._grid.shape)), axis=1)
        label = np.ones(len(p), dtype=np.int8)
        edt = np.full(len(p), np.inf)
        c = ijk[inb]
        label[inb] = self._grid[c[:, 0], c[:, 1], c[:, 2]]
        edt[inb] = self._edt[c[:, 0], c[:, 1], c[:, 2]]
        return label, edt

    @staticmethod
    def from_solid(solid: Any, tolerance: float | None = None, angular_tolerance: float = 0.2) -> "ShapeProbe":
        """Tessellate a build123d Solid/Shape (tolerance default: 1e-3 of its bounding-box diagonal)."""
        if not hasattr(solid, "tessellate"):
            raise InputError(f"cannot probe a {type(solid).__name__}; give a build123d Solid or a triangle mesh")
        if tolerance is None:
            bb = solid.bounding_box()
            diag = float(np.linalg.norm([bb.size.X, bb.size.Y, bb.size.Z]))
            if not np.isfinite(diag) or diag <= 0:
                raise InputError("the shape has an empty bounding box; give a non-empty solid")
            tolerance = 1e-3 * diag
        verts, tris = solid.tessellate(tolerance, angular_tolerance)
        v = np.array([[p.X, p.Y, p.Z] for p in verts], dtype=float)
        f = np.array(tris, dtype=np.int64)
        return ShapeProbe(v, f)

    @staticmethod
    def from_any(shape: Any) -> "ShapeProbe":
        """A ShapeProbe from a ShapeProbe, a build123d shape, a (vertices, faces) pair or a trimesh-like object."""
        if isinstance(shape, ShapeProbe):
            return shape
        if hasattr(shape, "tessellate"):
            return ShapeProbe.from_solid(shape)
        if hasattr(shape, "vertices") and hasattr(shape, "faces"):
            return ShapeProbe(shape.vertices, shape.faces)
        if isinstance(shape, (tuple, list)) and len(shape) == 2:
            return ShapeProbe(shape[0], shape[1])
        raise InputError(
            f"cannot use a {type(shape).__name__} as a shape; give a build123d Solid, a ShapeProbe or (vertices, faces)"
        )

    # ----------------------------------------------------------------- queries
    @property
    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        return self.bbox_min.copy(), self.bbox_max.copy()

    @property
    def n_triangles(self) -> int:
        return len(self.faces)

    def signed_distance(self, points, cap: float | None = None) -> np.ndarray:
        """Signed distance (mm) of each point to the surface: negative inside.

        cap (mm): magnitudes beyond cap are returned as +-cap (much faster for deep points).
        Without cap every point gets its distance (accurate to the tessellation).
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        n = len(p)
        out = np.zeros(n)
        if n == 0:
            return out
        label, edt = self._voxel(p)
        # guaranteed distance to the surface for far voxels (label != 0)
        lower = np.where(label != 0, np.maximum(edt - self._slop - self._h_occ, 0.0), 0.0)
        lower[~np.isfinite(edt)] = self._cell  # beyond the grid: >= 2 voxels outside the bounding box
        todo = np.arange(n)
        if cap is not None:
            cap = float(cap)
            fast = (label != 0) & (lower >= cap)
            out[fast] = label[fast] * cap
            todo = np.nonzero(~fast)[0]
        if len(todo) == 0:
            return out
        # per-point upper bound on the nearest-sample distance: edt + slop (inf outside the grid)
        bound = edt[todo] + self._slop + self._h
        if cap is not None:
            bound = np.minimum(bound, cap + 2 * self._h)
        # group by bound (rounded up to whole voxels) so each KD query prunes hard
        key = np.where(np.isfinite(bound), np.ceil(bound / self._cell), -1).astype(int)
        for kv in np.unique(key):
            grp = todo[key == kv]
            b = np.inf if kv < 0 else kv * self._cell * (1 + 1e-9)
            out[grp] = self._exact(p[grp], b, cap, label[grp])
        return out

    def _exact(self, pt: np.ndarray, bound: float, cap: float | None, label: np.ndarray) -> np.ndarray:
        """Distances via the KD-tree limited to `bound`; points with no sample in reach get +-cap."""
        out = np.zeros(len(pt))
        k = min(self._k, len(self._samples))
        dist_s, idx = self._tree.query(pt, k=k, distance_upper_bound=bound)
        idx = np.asarray(idx).reshape(len(pt), k)
        found = np.isfinite(np.asarray(dist_s).reshape(len(pt), k)[:, 0])
        if not found.all():
            miss = np.nonzero(~found)[0]
            if cap is None:  # cannot happen with a valid bound; fall back to an unbounded query
                out[miss] = self._exact(pt[miss], np.inf, None, label[miss])
            else:
                gs = label[miss].astype(float)
                unsure = gs == 0
                if unsure.any():  # near voxel, no sample within cap: only the sign is needed
                    sgn = np.sign(self._exact(pt[miss[unsure]], np.inf, None, label[miss[unsure]]))
                    gs[unsure] = np.where(sgn == 0, 1.0, sgn)
                out[miss] = gs * cap
        sel = np.nonzero(found)[0]
        if len(sel) == 0:
            return out
        pt, idx = pt[sel], idx[sel]
        valid = idx < len(self._samples)
        idx = np.where(valid, idx, idx[:, :1])  # pad missing neighbours with the nearest one
        m = len(pt)
        cand = self._sample_owner[idx]
        tri = self._tri[cand.reshape(-1)]
        pp = np.repeat(pt, k, axis=0)
        q, feature = _closest_points_on_triangles(pp, tri[:, 0], tri[:, 1], tri[:, 2])
        diff = pp - q
        dist = np.linalg.norm(diff, axis=1).reshape(m, k)
        best = np.arange(m) * k + dist.argmin(axis=1)
        pseudo = self._pseudo[cand.reshape(-1)[best], feature[best]]
        sign = np.sign(np.einsum("ij,ij->i", diff[best], pseudo))
        sign[sign == 0] = 1.0
        val = sign * dist.reshape(-1)[best]
        if cap is not None:
            val = np.clip(val, -cap, cap)
        out[sel] = val
        return out

    def contains(self, points, margin: float = 0.0) -> np.ndarray:
        """True for points at least `margin` (mm) inside the shape."""
        return self.signed_distance(points, cap=max(2 * margin, self._cell)) <= -margin

    def to_dict(self) -> dict[str, Any]:
        return {
            "n_triangles": self.n_triangles,
            "volume": self.volume,
            "centroid": self.centroid.tolist(),
            "bbox_min": self.bbox_min.tolist(),
            "bbox_max": self.bbox_max.tolist(),
            "diagonal": self.diagonal,
        }
