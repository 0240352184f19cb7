"""Pairs of triangles whose bounding boxes meet, from a uniform grid: the broad phase of the crossing test.

A sweep over one axis tests every pair that overlaps in x: on a 94k-triangle mesh that is 88M pairs for
0.6M real candidates (20 s).  Here each triangle's box is entered in the cells of a uniform grid it covers
(cell edge CELL_FACTOR times the median box size), and only triangles sharing a cell are paired.  A pair
sharing several cells is reported once: in the cell that holds the low corner of the two boxes'
intersection.  Triangles whose box covers more than MAX_CELLS cells (a few long ones) are paired with
every triangle by box tests instead.  Lengths in the mesh's units.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

CELL_FACTOR = 2.0  # cell edge / median box size: a triangle covers about 1-8 cells, a cell holds ~10
MAX_CELLS = 64  # boxes covering more cells are paired by brute force (rare: long needles, big facets)

Pairs = Iterator[tuple[np.ndarray, np.ndarray]]


def _meet(lo: np.ndarray, hi: np.ndarray, fi: np.ndarray, fj: np.ndarray) -> np.ndarray:
    return np.all((lo[fi] <= hi[fj]) & (lo[fj] <= hi[fi]), axis=1)


def masked_box_pairs(lo: np.ndarray, hi: np.ndarray, among: np.ndarray, chunk: int) -> Pairs:
    """Pairs (fi, fj) of meeting boxes with at least one triangle of the mask `among`, each pair once."""
    sel = np.flatnonzero(among)
    n = len(lo)
    rows = max(1, chunk // max(n, 1))
    for k in range(0, len(sel), rows):
        s = sel[k : k + rows]
        meet = np.all((lo[s, None, :] <= hi[None, :, :]) & (lo[None, :, :] <= hi[s, None, :]), axis=2)
        a, j = np.nonzero(meet)
        fi, fj = s[a], j
        # a pair of two masked triangles is met from both sides: keep it once; never a triangle with itself
        keep = (fi != fj) & (~among[fj] | (fi < fj))
        yield fi[keep], fj[keep]


def box_pairs(lo: np.ndarray, hi: np.ndarray, chunk: int = 400_000) -> Pairs:
    """Every pair (fi, fj) of triangles whose boxes [lo, hi] (m, 3) meet, each once, in slices of about
    `chunk` same-cell pairs so that the arrays stay small."""
    m = len(lo)
    if m < 2:
        return
    size = float(np.median((hi - lo).max(axis=1)))
    span = float((hi.max(axis=0) - lo.min(axis=0)).max())
    cell = max(CELL_FACTOR * size, span / 1024.0, 1e-300)  # at most 1024 cells a side: int64 keys stay exact
    origin = lo.min(axis=0)
    c_lo = np.floor((lo - origin) / cell).astype(np.int64)
    c_hi = np.floor((hi - origin) / cell).astype(np.int64)
    ext = c_hi - c_lo + 1
    n_cells = ext.prod(axis=1)
    big = n_cells > MAX_CELLS
    if big.any():
        yield from masked_box_pairs(lo, hi, big, chunk)
    small = np.flatnonzero(~big)
    # one (cell, triangle) entry per cell each small box covers
    counts = n_cells[small]
    tri = np.repeat(small, counts)
    local = np.arange(len(tri)) - np.repeat(np.cumsum(counts) - counts, counts)
    ex, ey = ext[tri, 0], ext[tri, 1]
    cx = c_lo[tri, 0] + local % ex
    cy = c_lo[tri, 1] + (local // ex) % ey
    cz = c_lo[tri, 2] + local // (ex * ey)
    side = int(c_hi.max()) + 2
    key = (cz * side + cy) * side + cx
    order = np.argsort(key, kind="stable")
    key, tri = key[order], tri[order]
    cells = np.stack([cx[order], cy[order], cz[order]], axis=1)
    # within a run of equal keys, entry p pairs with the entries after it in the run
    end = np.searchsorted(key, key, side="right")
    after = end - np.arange(len(key)) - 1
    csum = np.cumsum(after)
    start = 0
    while start < len(key):
        base = csum[start - 1] if start else 0
        stop = max(int(np.searchsorted(csum, base + chunk, side="right")), start + 1)
        sl = np.arange(start, stop)
        start = stop
        ii = np.repeat(sl, after[sl])
        if len(ii) == 0:
            continue
        off = np.arange(len(ii)) - np.repeat(np.cumsum(after[sl]) - after[sl], after[sl])
        jj = ii + 1 + off
        fi, fj = tri[ii], tri[jj]
        ok = _meet(lo, hi, fi, fj)
        # report a pair only in the cell of its boxes' common low corner: once however many cells it shares
        corner = np.floor((np.maximum(lo[fi], lo[fj]) - origin) / cell).astype(np.int64)
        ok &= np.all(corner == cells[ii], axis=1)
        yield fi[ok], fj[ok]
