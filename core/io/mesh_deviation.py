"""How far a simplified surface strays from the user's mesh: a two-sided sampled Hausdorff distance.

Both surfaces are sampled densely (every used vertex plus area-weighted random points, fixed seed); each
sample's distance to the *other* surface is the exact point-triangle distance to the nearest of the
triangles owning the `k` closest site points (centroids and area samples; scipy cKDTree), an upper bound;
the largest ones are then recomputed exactly against every triangle near enough (max_distance), so the
reported value is the exact Hausdorff distance of the samples.

Lengths are mm; `share` is the distance as a fraction of the bounding-box diagonal of the reference.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

DEVIATION_LIMIT = 0.002  # largest accepted Hausdorff distance / bbox diagonal (0.2 %)


@dataclass
class Deviation:
    """Two-sided distance between two closed surfaces (mm), and the max as a share of the diagonal."""

    hausdorff: float  # max of the two one-sided distances, mm
    to_simplified: float  # largest distance from a point of the reference to the simplified surface, mm
    to_reference: float  # largest distance from a point of the simplified surface to the reference, mm
    share: float  # hausdorff / bounding-box diagonal of the reference
    samples: int  # samples per surface

    def to_dict(self) -> dict:
        return asdict(self)


def _area_points(vertices: np.ndarray, faces: np.ndarray, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """`count` area-weighted uniform points on the triangles, and the triangle of each."""
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(faces), size=count, p=area / area.sum())
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1  # fold the unit square onto the triangle
    r1, r2 = np.where(flip, 1 - r1, r1), np.where(flip, 1 - r2, r2)
    t = tri[pick]
    return t[:, 0] + r1[:, None] * (t[:, 1] - t[:, 0]) + r2[:, None] * (t[:, 2] - t[:, 0]), pick


MAX_VERTEX_SAMPLES = 250_000  # every vertex of meshes up to ~500k triangles: a scan's spikes are vertices


def surface_samples(vertices: np.ndarray, faces: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    """The vertices the triangles use (a random MAX_VERTEX_SAMPLES of larger meshes) plus `count`
    area-weighted uniform points on them (n, 3).  (Simplifiers leave collapsed vertices in the array;
    those are not on the surface.)  A subset of 20k of the bunny's 35k vertices read 0.125 % where
    every vertex gives 0.154 %: the largest distances sit on single vertices of the scan."""
    used = np.unique(faces)
    if len(used) > MAX_VERTEX_SAMPLES:
        used = np.random.default_rng(seed).choice(used, size=MAX_VERTEX_SAMPLES, replace=False)
    return np.concatenate([vertices[used], _area_points(vertices, faces, count, seed)[0]])


def distance_to_surface(
    points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, k: int = 12, chunk: int = 200_000, seed: int = 7
) -> np.ndarray:
    """Upper bound of each point's distance to the surface: exact point-triangle distances to the
    triangles of the k nearest of the surface's site points (every centroid plus area-weighted points,
    so that a large triangle is found from anywhere above it)."""
    from scipy.spatial import cKDTree
    from trimesh.triangles import closest_point

    tri = vertices[faces]
    extra, owner = _area_points(vertices, faces, max(2 * len(faces), 20_000), seed)
    sites = np.concatenate([tri.mean(axis=1), extra])
    owners = np.concatenate([np.arange(len(faces)), owner])
    k = min(k, len(sites))
    tree = cKDTree(sites)
    out = np.empty(len(points))
    step = max(1, chunk // k)
    for s in range(0, len(points), step):
        p = points[s : s + step]
        _, idx = tree.query(p, k=k)
        cand = owners[np.asarray(idx).reshape(len(p), k)]
        q = np.repeat(p, k, axis=0)
        c = closest_point(tri[cand.ravel()], q)
        out[s : s + step] = np.linalg.norm(c - q, axis=1).reshape(len(p), k).min(axis=1)
    return out


def max_distance(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> float:
    """The exact largest distance from the points to the surface: upper bounds for all points
    (distance_to_surface), then exact distances (every triangle whose box lies within the bound) in
    decreasing bound order, until no remaining bound can beat the largest exact distance found."""
    from trimesh.triangles import closest_point

    ub = distance_to_surface(points, vertices, faces)
    tri = vertices[faces]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    best = 0.0
    for i in np.argsort(-ub):
        if ub[i] <= best:
            break
        p = points[i]
        gap = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        near = np.flatnonzero(np.einsum("ij,ij->i", gap, gap) <= ub[i] ** 2)
        c = closest_point(tri[near], np.repeat(p[None], len(near), axis=0))
        best = max(best, float(np.linalg.norm(c - p, axis=1).min()))
    return best


def hausdorff(
    reference: tuple[np.ndarray, np.ndarray],
    simplified: tuple[np.ndarray, np.ndarray],
    samples: int = 20_000,
    seed: int = 0,
) -> Deviation:
    """Two-sided sampled Hausdorff distance between two triangle meshes ((vertices, faces) each, mm)."""
    (va, fa), (vb, fb) = reference, simplified
    pa = surface_samples(va, fa, samples, seed)
    pb = surface_samples(vb, fb, samples, seed + 1)
    to_b = max_distance(pa, vb, fb)
    to_a = max_distance(pb, va, fa)
    diag = float(np.linalg.norm(np.ptp(va, axis=0)))
    h = max(to_a, to_b)
    return Deviation(h, to_b, to_a, h / diag, samples)
