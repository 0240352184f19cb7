"""Pairs of triangles whose bounding boxes meet, from uniform grids: the broad phase of the crossing test.

A sweep over one axis tests every pair that overlaps in x: on a 94k-triangle mesh that is 88M pairs for
0.6M real candidates (20 s).  Here each triangle's box is entered in the cells of a uniform grid it covers
(cell edge CELL_FACTOR times the median box size), and only triangles sharing a cell are paired.  A pair
sharing several cells is reported once: in the cell that holds the low corner of the two boxes'
intersection.  Triangles whose box covers more than MAX_CELLS cells (long needles: the strips of a
fillet, 8 % of a rounded part's triangles) go to coarser grids (LEVEL_RATIO times coarser each), where
each is paired with the smaller triangles and those of its own level; their pairs come out in the
order of a brute-force pass over them (by the long triangle, then its partner, in slices of
chunk // n of them), so the crossings found and their order do not depend on the grid.  Lengths in
the mesh's units.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

CELL_FACTOR = 2.0  # cell edge / median box size: a triangle covers about 1-8 cells, a cell holds ~10
MAX_CELLS = 64  # boxes covering more cells go to a coarser grid (rare: long needles, big facets)
LEVEL_RATIO = 4.0  # cell edge of one coarser grid / the finer one's

Pairs = Iterator[tuple[np.ndarray, np.ndarray]]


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


def _cover(lo: np.ndarray, hi: np.ndarray, origin: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """First cell index (m, 3) and cell counts per axis (m, 3) of each box in the grid of edge `cell`."""
    c_lo = np.floor((lo - origin) / cell).astype(np.int64)
    return c_lo, np.floor((hi - origin) / cell).astype(np.int64) - c_lo + 1


def _entries(c_lo: np.ndarray, ext: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One (cell key, box, cell) entry per cell each of `boxes` covers, sorted by key (stable)."""
    counts = ext[boxes].prod(axis=1)
    tri = np.repeat(boxes, counts)
    local = np.arange(len(tri)) - np.repeat(np.cumsum(counts) - counts, counts)
    ex, ey = ext[tri, 0], ext[tri, 1]
    cells = np.stack(
        [c_lo[tri, 0] + local % ex, c_lo[tri, 1] + (local // ex) % ey, c_lo[tri, 2] + local // (ex * ey)], axis=1
    )
    side = int((c_lo + ext).max()) + 2
    key = (cells[:, 2] * side + cells[:, 1]) * side + cells[:, 0]
    order = np.argsort(key, kind="stable")
    return key[order], tri[order], cells[order]


def _kept(lo, hi, origin, cell, fi, fj, cells_i) -> np.ndarray:
    """Boxes meet, and this cell holds the low corner of their intersection (each pair once).  The
    corner is computed only for the pairs that meet (a fifth of a cell's pairs on a fine mesh).
    The meet test gathers one coordinate at a time from contiguous rows: a third faster than
    gathering (k, 3) rows of lo and hi for every pair, with the same comparisons."""
    lo_t, hi_t = np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)
    ok = np.ones(len(fi), dtype=bool)
    for lo_k, hi_k in zip(lo_t, hi_t):
        ok &= (lo_k[fi] <= hi_k[fj]) & (lo_k[fj] <= hi_k[fi])
    sel = np.flatnonzero(ok)
    corner = np.floor((np.maximum(lo[fi[sel]], lo[fj[sel]]) - origin) / cell).astype(np.int64)
    ok[sel] = np.all(corner == cells_i[sel], axis=1)
    return ok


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
    c_lo, ext = _cover(lo, hi, origin, cell)
    big = ext.prod(axis=1) > MAX_CELLS
    if big.any():
        yield from _long_pairs(lo, hi, origin, cell, big, chunk)
    key, tri, cells = _entries(c_lo, ext, np.flatnonzero(~big))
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
        ok = _kept(lo, hi, origin, cell, fi, fj, cells[ii])
        yield fi[ok], fj[ok]


def _long_pairs(lo: np.ndarray, hi: np.ndarray, origin: np.ndarray, cell: float, big: np.ndarray, chunk: int) -> Pairs:
    """The pairs with a triangle of `big` (its box covers more than MAX_CELLS cells of the finest grid),
    as masked_box_pairs(lo, hi, big, chunk) yields them (same pairs, orientation, order and slices).

    Level by level, coarser grids take the boxes that now cover at most MAX_CELLS cells; each is paired
    with the boxes of its level (after it in a cell) and with every box of a finer level (all in its cells)."""
    finer = ~big
    rest = np.flatnonzero(big)
    found_i, found_j = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    while len(rest):
        cell *= LEVEL_RATIO
        c_lo, ext = _cover(lo, hi, origin, cell)
        fits = ext[rest].prod(axis=1) <= MAX_CELLS  # all of them once the cell exceeds the span (8 cells)
        owners, rest = rest[fits], rest[~fits]
        for fi, fj in _level_pairs(lo, hi, origin, cell, c_lo, ext, owners, np.flatnonzero(finer), chunk):
            found_i.append(fi)
            found_j.append(fj)
        finer[owners] = True
    fi, fj = np.concatenate(found_i), np.concatenate(found_j)
    # masked_box_pairs' orientation: the long triangle first (the lower index when both are long)
    swap = ~big[fi] | (big[fj] & (fj < fi))
    fi, fj = np.where(swap, fj, fi), np.where(swap, fi, fj)
    order = np.lexsort((fj, fi))
    fi, fj = fi[order], fj[order]
    sel = np.flatnonzero(big)
    rows = max(1, chunk // max(len(lo), 1))
    group = np.searchsorted(sel, fi) // rows  # the brute-force slice each pair falls in
    cuts = np.flatnonzero(np.diff(group)) + 1
    for a, b in zip(np.split(fi, cuts), np.split(fj, cuts)):
        yield a, b


def _level_pairs(lo, hi, origin, cell, c_lo, ext, owners, finer, chunk) -> Pairs:
    """Pairs (owner, other) of meeting boxes in the grid of edge `cell`: owner-owner once, owner-finer."""
    boxes = np.concatenate([finer, owners])
    own = np.zeros(len(lo), dtype=np.int64)
    own[owners] = 1
    key, tri, cells = _entries(c_lo, ext, boxes)
    key2 = 2 * key + own[tri]  # within a cell: the finer boxes first, then the owners
    order = np.argsort(key2, kind="stable")
    key, key2, tri, cells = key[order], key2[order], tri[order], cells[order]
    pos = np.flatnonzero(own[tri] == 1)
    first = np.searchsorted(key, key[pos], side="left")
    n_fine = np.searchsorted(key2, 2 * key[pos] + 1, side="left") - first
    n_after = np.searchsorted(key, key[pos], side="right") - pos - 1
    count = n_fine + n_after
    csum = np.cumsum(count)
    start = 0
    while start < len(pos):
        base = csum[start - 1] if start else 0
        stop = max(int(np.searchsorted(csum, base + chunk, side="right")), start + 1)
        sl = np.arange(start, stop)
        start = stop
        k = np.repeat(sl, count[sl])
        if len(k) == 0:
            continue
        off = np.arange(len(k)) - np.repeat(np.cumsum(count[sl]) - count[sl], count[sl])
        ii = pos[k]
        jj = np.where(off < n_fine[k], first[k] + off, ii + 1 + off - n_fine[k])
        fi, fj = tri[ii], tri[jj]
        ok = _kept(lo, hi, origin, cell, fi, fj, cells[ii])
        yield fi[ok], fj[ok]
