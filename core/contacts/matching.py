"""Pairs of planar faces (different parts) on one plane with opposite normals whose boxes overlap.

Faces are grouped by plane without enumerating same-side pairs (a grid of 10^3 boxes has
hundreds of faces per plane): each face gets a canonical plane key (normal signed towards a
fixed generic vector, offset from the model centre / length), keys are hashed into cells of the
tolerance size, neighbouring occupied cells are merged into plane clusters, and inside a cluster
only faces of opposite sides are compared (dense numpy tests: normals, separation, boxes).
"""

from __future__ import annotations

import itertools

import numpy as np

from core.contacts.faces import FaceTable

# a generic direction: a normal perpendicular to it is practically impossible (and handled anyway)
_GENERIC = np.array([0.5377, 0.8339, 0.1257])
_GENERIC = _GENERIC / np.linalg.norm(_GENERIC)
_OFFSETS = np.array(list(itertools.product((-1, 0, 1), repeat=4)))
# row codes must fit an int64: beyond this product of distinct values per column, rows are sorted
_MAX_CODE = 2.0**62


def _clusters(keys: np.ndarray, h: float) -> np.ndarray:
    """Cluster label per key: keys within h (max norm) of each other end up in one cluster.

    Keys are hashed into cells of size h; occupied cells that are neighbours (max-norm distance 1)
    are joined, and the clusters are the connected components.  Neighbours are found for all cells
    at once: the cells and their 80 shifted copies are numbered together (a Python loop over cells
    and offsets took 0.9 s for the 3k faces of a bunny part, this takes 0.05 s)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    cells = np.floor(keys / h).astype(np.int64)
    uniq, inverse = np.unique(cells, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    n = len(uniq)
    shifts = _OFFSETS[np.any(_OFFSETS != 0, axis=1)]
    shifted = (uniq[None, :, :] + shifts[:, None, :]).reshape(-1, uniq.shape[1])
    ids = _row_ids(np.vstack([uniq, shifted]))
    cell_of_id = np.full(int(ids.max()) + 1, -1, dtype=np.int64)
    cell_of_id[ids[:n]] = np.arange(n)
    other = cell_of_id[ids[n:]]
    src = np.tile(np.arange(n), len(shifts))
    hit = other >= 0
    graph = coo_matrix((np.ones(int(hit.sum())), (src[hit], other[hit])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels[inverse]


def _row_ids(rows: np.ndarray) -> np.ndarray:
    """An id per row of an integer array, equal iff the rows are equal.  Each column is ranked on
    its own and the ranks are combined into one int64 (np.unique with axis=0 sorts the rows as
    bytes, 8x slower); too many distinct values for one int64 fall back to that."""
    ranks, radix = [], []
    for col in rows.T:
        vals, inv = np.unique(col, return_inverse=True)
        ranks.append(inv.reshape(-1).astype(np.int64))
        radix.append(len(vals))
    if float(np.prod(np.array(radix, dtype=float))) >= _MAX_CODE:
        return np.unique(rows, axis=0, return_inverse=True)[1].reshape(-1)
    code = np.zeros(len(rows), dtype=np.int64)
    for r, k in zip(ranks, radix):
        code = code * k + r
    return np.unique(code, return_inverse=True)[1].reshape(-1)


def candidate_face_pairs(table: FaceTable, angle: float, distance: float, gap: float, sliver: float) -> np.ndarray:
    """(P, 2) face index pairs (f, g), different parts, f < g, that may touch over an area.

    angle (rad): normals this close to opposite; distance (mm): planes this close coincide;
    gap (mm): faces up to gap apart count; sliver (mm): overlaps thinner than this are ignored,
    so face boxes must overlap by a fraction of it along every in-plane axis.
    """
    ids = np.flatnonzero(table.planar)
    if len(ids) < 2:
        return np.zeros((0, 2), dtype=int)
    length = table.length
    n = table.normal[ids]
    proj = n @ _GENERIC
    sign = np.where(proj >= 0, 1.0, -1.0)
    # faces nearly perpendicular to the generic vector could be signed either way: enter them twice
    twice = np.abs(proj) < 1e-6
    idx = np.concatenate([ids, ids[twice]])
    sgn = np.concatenate([sign, -sign[twice]])
    canon = table.normal[idx] * sgn[:, None]
    offset = np.einsum("ij,ij->i", canon, table.origin[idx] - table.center) / length
    # the face on the + side (outward along canon) sits gap/2 lower: partners then differ by <= gap/2
    side = sgn > 0
    offset = offset + np.where(side, 0.5 * gap / length, 0.0)
    keys = np.column_stack([canon, offset])
    h = 2.0 * angle + (0.5 * gap + distance) / length
    labels = _clusters(keys, h)
    found: list[np.ndarray] = []
    order = np.argsort(labels, kind="stable")
    bounds = np.flatnonzero(np.diff(labels[order])) + 1
    for group in np.split(order, bounds):
        plus, minus = group[side[group]], group[~side[group]]
        if len(plus) == 0 or len(minus) == 0:
            continue
        f, g = idx[plus], idx[minus]
        for chunk in range(0, len(f), 256):  # dense tests in chunks: |F+| x |F-| per plane
            ff = f[chunk : chunk + 256]
            pair = _dense_test(table, ff, g, angle, distance, gap, sliver)
            if len(pair):
                found.append(pair)
    if not found:
        return np.zeros((0, 2), dtype=int)
    pairs = np.vstack(found)
    pairs = np.sort(pairs, axis=1)
    return np.unique(pairs, axis=0)


def _dense_test(
    table: FaceTable, f: np.ndarray, g: np.ndarray, angle: float, distance: float, gap: float, sliver: float
) -> np.ndarray:
    nf, ng = table.normal[f][:, None, :], table.normal[g][None, :, :]
    ok = table.part[f][:, None] != table.part[g][None, :]
    ok &= np.linalg.norm(nf + ng, axis=2) <= 2.0 * np.sin(0.5 * angle) + 1e-15
    sep = np.einsum(
        "abk,abk->ab",
        np.broadcast_to(nf, (len(f), len(g), 3)),
        table.origin[g][None, :, :] - table.origin[f][:, None, :],
    )
    ok &= (sep >= -distance) & (sep <= gap + distance)
    if not ok.any():
        return np.zeros((0, 2), dtype=int)
    a, b = np.nonzero(ok)
    ff, gg = f[a], g[b]
    bf, bg = table.bbox[ff], table.bbox[gg]
    ext = np.minimum(bf[:, 3:], bg[:, 3:]) - np.maximum(bf[:, :3], bg[:, :3])
    # an area overlap at least 2*sliver wide projects onto axis k with length >= 2*sliver*sqrt(1 - n_k^2)
    # (the faces' planes are up to gap + distance apart, which shifts their boxes by that times |n_k|)
    nk = np.abs(table.normal[ff])
    need = 0.5 * sliver * np.sqrt(np.clip(1.0 - nk**2, 0.0, 1.0)) - (gap + distance) * nk - distance
    keep = np.all(ext > need, axis=1)
    return np.column_stack([ff[keep], gg[keep]])
