"""Triangle pairs of a mesh that cross each other: the self-intersection search of scanned meshes
(core.io.mesh refuses such inputs) and of realized parts' tessellations (core.realize.tiling's screen).

Candidates come from bounding-box overlap (a sweep over x, or a mask of triangles to test against all);
each candidate pair is decided by segment/triangle tests (Moeller-Trumbore).  Coordinates in mm.
"""
from __future__ import annotations

import numpy as np


def _segments_hit_triangles(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray,
                            eps: float = 1e-9) -> np.ndarray:
    """Row-wise: does segment p->q cross the interior of triangle abc (Moeller-Trumbore, strict)?"""
    d = q - p
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    scale = np.linalg.norm(d, axis=1) * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    ok = np.abs(det) > 1e-12 * scale  # parallel / coplanar: not detected here
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p - a
    uu = inv * np.einsum("ij,ij->i", s, h)
    qq = np.cross(s, e1)
    vv = inv * np.einsum("ij,ij->i", d, qq)
    tt = inv * np.einsum("ij,ij->i", e2, qq)
    return ok & (uu > eps) & (vv > eps) & (uu + vv < 1 - eps) & (tt > eps) & (tt < 1 - eps)


def _sweep_candidates(lo: np.ndarray, hi: np.ndarray, chunk: int):
    """Index arrays (fi, fj) of triangle pairs whose bounding boxes meet, from a sweep over x, in slices
    of about `chunk` x-overlapping pairs so that the pair arrays stay small."""
    order = np.argsort(lo[:, 0], kind="stable")
    xs = lo[order, 0]
    end = np.searchsorted(xs, hi[order, 0], side="right")
    idx = np.arange(len(order))
    counts = np.maximum(end - idx - 1, 0)
    csum = np.cumsum(counts)
    start = 0
    while start < len(order):
        base = csum[start - 1] if start else 0
        stop = max(int(np.searchsorted(csum, base + chunk, side="right")), start + 1)
        sl = slice(start, stop)
        start = stop
        ii = np.repeat(idx[sl], counts[sl])
        if len(ii) == 0:
            continue
        off = np.arange(len(ii)) - np.repeat(np.cumsum(counts[sl]) - counts[sl], counts[sl])
        fi, fj = order[ii], order[ii + 1 + off]
        keep = np.all((lo[fi] <= hi[fj]) & (lo[fj] <= hi[fi]), axis=1)
        yield fi[keep], fj[keep]


def _masked_candidates(lo: np.ndarray, hi: np.ndarray, among: np.ndarray, chunk: int):
    """Like _sweep_candidates, only pairs with at least one triangle of the mask `among` (each once)."""
    sel = np.flatnonzero(among)
    n = len(lo)
    rows = max(1, chunk // max(n, 1))
    for k in range(0, len(sel), rows):
        s = sel[k:k + rows]
        meet = np.all((lo[s, None, :] <= hi[None, :, :]) & (lo[None, :, :] <= hi[s, None, :]), axis=2)
        a, j = np.nonzero(meet)
        fi, fj = s[a], j
        # a pair of two masked triangles is met from both sides: keep it once; never a triangle with itself
        keep = (fi != fj) & (~among[fj] | (fi < fj))
        yield fi[keep], fj[keep]


def _crossing(tri: np.ndarray, faces: np.ndarray, fi: np.ndarray, fj: np.ndarray) -> np.ndarray:
    """The candidate pairs (k, 2) whose triangles cross.  Pairs sharing an edge are skipped (on a
    manifold they can only overlap coplanarly), pairs sharing one vertex test their opposite edges."""
    found = [np.zeros((0, 2), dtype=np.int64)]
    A, B = faces[fi], faces[fj]
    shared = (A[:, :, None] == B[:, None, :])
    n_shared = shared.sum(axis=(1, 2))
    # no shared vertex: any of the six edges crossing the other triangle
    sel = np.flatnonzero(n_shared == 0)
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
        hit = (_segments_hit_triangles(pa, qa, tb[:, 0], tb[:, 1], tb[:, 2])
               | _segments_hit_triangles(pb, qb, ta[:, 0], ta[:, 1], ta[:, 2]))
        found.append(np.stack([fi[sel[hit]], fj[sel[hit]]], axis=1))
    return np.concatenate(found)


def self_intersecting_pairs(vertices: np.ndarray, faces: np.ndarray, *, among: np.ndarray | None = None,
                            chunk: int = 400_000) -> np.ndarray:
    """Triangle index pairs (k, 2) whose triangles cross each other.

    among: optional boolean mask over the triangles; then only pairs with at least one triangle in it
    are tested (a realized part's cut faces against everything: crossings among the input's own
    triangles are not wanted there, and skipping them is what makes the test cheap).
    """
    tri = vertices[faces]
    pad = 1e-9 * float(np.linalg.norm(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    lo, hi = tri.min(axis=1) - pad, tri.max(axis=1) + pad
    cands = (_sweep_candidates(lo, hi, chunk) if among is None
             else _masked_candidates(lo, hi, np.asarray(among, dtype=bool), chunk))
    found = [np.zeros((0, 2), dtype=np.int64)]
    for fi, fj in cands:
        if len(fi):
            found.append(_crossing(tri, faces, fi, fj))
    return np.concatenate(found)


def count_self_intersections(vertices: np.ndarray, faces: np.ndarray) -> tuple[int, np.ndarray | None]:
    """Number of crossing triangle pairs and a point near one crossing (None if there is none)."""
    pairs = self_intersecting_pairs(vertices, faces)
    if len(pairs) == 0:
        return 0, None
    return len(pairs), vertices[faces[pairs[0, 0]]].mean(axis=0)
