"""Triangle pairs of a mesh that cross each other: the self-intersection search of scanned meshes
(core.io.mesh refuses such inputs) and of realized parts' tessellations (core.realize.tiling's screen).

Candidates come from bounding-box overlap (a uniform grid, core.geometry.box_pairs, or a mask of triangles);
each candidate pair is decided by segment/triangle tests (Moeller-Trumbore).  Coordinates in mm.
"""

from __future__ import annotations

import numpy as np

from core.geometry.box_pairs import box_pairs, masked_box_pairs


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays: np.cross's products and differences, in its order (so
    the same bits), without its axis handling and dtype copies (a third of the screen's time)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2, b0, b1, b2 = a[..., 0], a[..., 1], a[..., 2], b[..., 0], b[..., 1], b[..., 2]
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def _segments_hit_triangles(
    p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, eps: float = 1e-9
) -> np.ndarray:
    """Row-wise: does segment p->q cross the interior of triangle abc (Moeller-Trumbore, strict)?"""
    d = q - p
    e1, e2 = b - a, c - a
    h = _cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    scale = np.linalg.norm(d, axis=1) * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    ok = np.abs(det) > 1e-12 * scale  # parallel / coplanar: not detected here
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p - a
    uu = inv * np.einsum("ij,ij->i", s, h)
    qq = _cross(s, e1)
    vv = inv * np.einsum("ij,ij->i", d, qq)
    tt = inv * np.einsum("ij,ij->i", e2, qq)
    return ok & (uu > eps) & (vv > eps) & (uu + vv < 1 - eps) & (tt > eps) & (tt < 1 - eps)


def _apart(pts: np.ndarray, corner: np.ndarray, n: np.ndarray, norm: np.ndarray, margin: float) -> np.ndarray:
    """Row-wise: do all points pts (k, m, 3) lie farther than margin (mm) on one side of the plane of a
    triangle with first corner `corner` (k, 3), normal n = (b - a) x (c - a) (k, 3) and |n| = norm (k,)?
    For a triangle pts, no edge of either triangle can then cross the other's interior (the
    Moeller-Trumbore tests below would find t outside [0, 1] by at least margin / edge length, far
    beyond their eps); for a segment, it cannot cross the triangle.  Degenerate triangle: no."""
    h = np.einsum("ikj,ij->ik", pts - corner[:, None], n)  # corner heights times |n|
    lim = margin * norm[:, None]
    return (norm > 0) & (np.all(h > lim, axis=1) | np.all(h < -lim, axis=1))


def triangle_normals(tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle (m, 3, 3): n = (b - a) x (c - a) (m, 3) and |n| (m,), made once per mesh for _apart."""
    n = _cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return n, np.linalg.norm(n, axis=1)


def _crossing(
    tri: np.ndarray, faces: np.ndarray, fi: np.ndarray, fj: np.ndarray, margin: float, normals: tuple
) -> np.ndarray:
    """The candidate pairs (k, 2) whose triangles cross.  Pairs sharing an edge are skipped (on a
    manifold they can only overlap coplanarly), pairs sharing one vertex test their opposite edges.
    margin (mm): pairs with one triangle wholly that far on one side of the other's plane are not
    tested (they cannot cross; most candidate pairs of a fine mesh are such neighbours).
    normals: triangle_normals(tri)."""
    nrm, size = normals

    def apart(pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        return _apart(pts, tri[t, 0], nrm[t], size[t], margin)

    found = [np.zeros((0, 2), dtype=np.int64)]
    A, B = faces[fi], faces[fj]
    shared = A[:, :, None] == B[:, None, :]
    n_shared = shared.sum(axis=(1, 2))
    # no shared vertex: any of the six edges crossing the other triangle
    sel = np.flatnonzero(n_shared == 0)
    if len(sel):
        ta, tb = tri[fi[sel]], tri[fj[sel]]
        sel = sel[~(apart(ta, fj[sel]) | apart(tb, fi[sel]))]
    if len(sel):
        ta, tb = tri[fi[sel]], tri[fj[sel]]
        hit = np.zeros(len(sel), dtype=bool)
        for k in range(3):
            p, q = ta[:, k], ta[:, (k + 1) % 3]
            hit |= _segments_hit_triangles(p, q, tb[:, 0], tb[:, 1], tb[:, 2])
            p, q = tb[:, k], tb[:, (k + 1) % 3]
            hit |= _segments_hit_triangles(p, q, ta[:, 0], ta[:, 1], ta[:, 2])
        found.append(np.stack([fi[sel[hit]], fj[sel[hit]]], axis=1))
    # one shared vertex: the edge opposite the shared vertex, in each triangle
    sel = np.flatnonzero(n_shared == 1)
    if len(sel):
        sh = shared[sel]
        ka = np.argmax(sh.any(axis=2), axis=1)
        kb = np.argmax(sh.any(axis=1), axis=1)
        ta, tb = tri[fi[sel]], tri[fj[sel]]
        r = np.arange(len(sel))
        pa, qa = ta[r, (ka + 1) % 3], ta[r, (ka + 2) % 3]
        pb, qb = tb[r, (kb + 1) % 3], tb[r, (kb + 2) % 3]
        # each opposite edge wholly off the other's plane: neither test below can hit
        test = ~(apart(np.stack([pa, qa], axis=1), fj[sel]) & apart(np.stack([pb, qb], axis=1), fi[sel]))
        sel, ta, tb, pa, qa, pb, qb = sel[test], ta[test], tb[test], pa[test], qa[test], pb[test], qb[test]
        hit = _segments_hit_triangles(pa, qa, tb[:, 0], tb[:, 1], tb[:, 2]) | _segments_hit_triangles(
            pb, qb, ta[:, 0], ta[:, 1], ta[:, 2]
        )
        found.append(np.stack([fi[sel[hit]], fj[sel[hit]]], axis=1))
    return np.concatenate(found)


def self_intersecting_pairs(
    vertices: np.ndarray, faces: np.ndarray, *, among: np.ndarray | None = None, chunk: int = 400_000
) -> np.ndarray:
    """Triangle index pairs (k, 2) whose triangles cross each other.

    among: optional boolean mask over the triangles; then only pairs with at least one triangle in it
    are tested (a realized part's cut faces against everything: crossings among the input's own
    triangles are not wanted there, and skipping them is what makes the test cheap).
    """
    tri = vertices[faces]
    diag = float(np.linalg.norm(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    pad = 1e-9 * diag
    lo, hi = tri.min(axis=1) - pad, tri.max(axis=1) + pad
    cands = (
        box_pairs(lo, hi, chunk) if among is None else masked_box_pairs(lo, hi, np.asarray(among, dtype=bool), chunk)
    )
    found = [np.zeros((0, 2), dtype=np.int64)]
    normals = triangle_normals(tri)
    for fi, fj in cands:
        if len(fi):
            found.append(_crossing(tri, faces, fi, fj, 1e-7 * diag, normals))
    return np.concatenate(found)


def count_self_intersections(vertices: np.ndarray, faces: np.ndarray) -> tuple[int, np.ndarray | None]:
    """Number of crossing triangle pairs and a point near one crossing (None if there is none)."""
    pairs = self_intersecting_pairs(vertices, faces)
    if len(pairs) == 0:
        return 0, None
    return len(pairs), vertices[faces[pairs[0, 0]]].mean(axis=0)
