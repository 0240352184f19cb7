"""Overlap regions of matched face pairs and the hull points of each region (vectorized shapely).

For every pair (f in part i, g in part j) both faces are projected into one plane frame; the
overlap is their polygon intersection (holes and non-convex outlines included).  Each connected
piece is cleaned by a morphological opening (erode then dilate by `sliver`, mitred so convex
corners come back exactly), which removes round-off slivers and spikes where edges of the two
faces nearly coincide; its convex hull's vertices (collinear ones dropped) are the contact points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from core.contacts.faces import FaceTable

_POLYGON = 3  # shapely type id


@dataclass
class PairFrames:
    """Per pair: faces f (part i) and g (part j, part_i < part_j), part j's outward normal n_j,
    f's normal n_f, in-plane basis u, v, origin on f's plane, separation (mm) from f to g."""

    f: np.ndarray
    g: np.ndarray
    n_f: np.ndarray
    n_j: np.ndarray
    u: np.ndarray
    v: np.ndarray
    origin: np.ndarray
    sep: np.ndarray


def pair_frames(table: FaceTable, pairs: np.ndarray) -> PairFrames:
    f, g = pairs[:, 0].copy(), pairs[:, 1].copy()
    swap = table.part[f] > table.part[g]
    f[swap], g[swap] = pairs[swap, 1], pairs[swap, 0]
    n_f, n_g = table.normal[f], table.normal[g]
    n_j = n_g - n_f
    n_j /= np.linalg.norm(n_j, axis=1, keepdims=True)  # averaged over both faces
    helper = np.eye(3)[np.argmin(np.abs(n_j), axis=1)]
    u = np.cross(n_j, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(n_j, u)
    o_f = table.origin[f]
    sep = np.einsum("ij,ij->i", n_f, table.origin[g] - o_f)
    # the model centre projected on f's plane: small in-plane coordinates wherever the model sits
    origin = table.center - np.einsum("ij,ij->i", n_f, table.center - o_f)[:, None] * n_f
    return PairFrames(f, g, n_f, n_j, u, v, origin, sep)


def _face_polygons(table: FaceTable, faces: np.ndarray, frame: np.ndarray, fr: PairFrames) -> np.ndarray:
    """One shapely polygon per entry of faces, in the plane frame fr[frame]."""
    loops, ring_poly = [], []
    for p, face in enumerate(faces.tolist()):
        for lp in table.loops(face):
            loops.append(lp)
            ring_poly.append(p)
    out = np.full(len(faces), None, dtype=object)
    if not loops:
        return out
    counts = np.array([len(lp) for lp in loops])
    pts = np.vstack(loops)
    pt_frame = np.repeat(frame[np.asarray(ring_poly)], counts)
    d = pts - fr.origin[pt_frame]
    xy = np.column_stack([np.einsum("ij,ij->i", d, fr.u[pt_frame]), np.einsum("ij,ij->i", d, fr.v[pt_frame])])
    # close every ring explicitly
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    ring_of_pt = np.repeat(np.arange(len(loops)), counts)
    closing = xy[starts]
    xy_all = np.insert(xy, np.cumsum(counts), closing, axis=0)
    ring_all = np.insert(ring_of_pt, np.cumsum(counts), np.arange(len(loops)))
    rings = shapely.linearrings(xy_all, indices=ring_all)
    shapely.polygons(rings, indices=np.asarray(ring_poly), out=out)
    bad = ~shapely.is_valid(out)
    if bad.any():
        out[bad] = shapely.make_valid(out[bad])
    return out


def _drop_collinear(xy: np.ndarray, ring: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Remove ring vertices within tol of the line through their neighbours (rings of >= 3 kept).

    xy (N, 2) grouped by ring id (sorted).  Never removes two neighbours in one pass, so a
    doubled corner loses one copy, not both.
    """
    while True:
        counts = np.bincount(ring, minlength=ring.max() + 1 if len(ring) else 0)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        pos = np.arange(len(ring)) - starts[ring]
        m = counts[ring]
        prev = starts[ring] + (pos - 1) % m
        nxt = starts[ring] + (pos + 1) % m
        edge = xy[nxt] - xy[prev]
        rel = xy - xy[prev]
        cross = edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0]
        elen = np.linalg.norm(edge, axis=1)
        dist = np.where(elen > 0, np.abs(cross) / np.where(elen > 0, elen, 1.0), np.linalg.norm(rel, axis=1))
        raw = dist <= tol
        flag = raw & ~raw[prev]  # of a run of flagged vertices remove only the first per pass
        removed = np.bincount(ring[flag], minlength=len(counts))
        flag &= (counts - removed)[ring] >= 3
        if not flag.any():
            return xy, ring
        xy, ring = xy[~flag], ring[~flag]


@dataclass
class Regions:
    """Contact regions: pair index into the frames, area (mm^2), hull points (3D) per region."""

    pair: np.ndarray
    area: np.ndarray
    points: list[np.ndarray]


def overlap_regions(table: FaceTable, fr: PairFrames, sliver: float) -> Regions:
    """Connected overlap regions (wider than 2 sliver) of every pair, with their hull vertices."""
    npair = len(fr.f)
    if npair == 0:
        return Regions(np.zeros(0, int), np.zeros(0), [])
    frame = np.concatenate([np.arange(npair), np.arange(npair)])
    polys = _face_polygons(table, np.concatenate([fr.f, fr.g]), frame, fr)
    pf, pg = polys[:npair], polys[npair:]
    ok = ~(shapely.is_missing(pf) | shapely.is_missing(pg))
    inter = np.full(npair, None, dtype=object)
    inter[ok] = shapely.intersection(pf[ok], pg[ok])
    parts, owner = shapely.get_parts(inter, return_index=True)
    keep = (shapely.get_type_id(parts) == _POLYGON) & (shapely.area(parts) > 0)
    parts, owner = parts[keep], owner[keep]
    opened = shapely.buffer(
        shapely.buffer(parts, -sliver, join_style="mitre", mitre_limit=50.0),
        sliver,
        join_style="mitre",
        mitre_limit=50.0,
    )
    pieces, idx = shapely.get_parts(opened, return_index=True)
    owner = owner[idx]
    keep = (shapely.get_type_id(pieces) == _POLYGON) & (shapely.area(pieces) > 0)
    pieces, owner = pieces[keep], owner[keep]
    hulls = shapely.convex_hull(pieces)
    keep = (shapely.get_type_id(hulls) == _POLYGON) & (shapely.area(hulls) > 0)
    pieces, owner, hulls = pieces[keep], owner[keep], hulls[keep]
    if len(hulls) == 0:
        return Regions(np.zeros(0, int), np.zeros(0), [])
    xy, ring = shapely.get_coordinates(shapely.get_exterior_ring(hulls), return_index=True)
    last = np.r_[ring[1:] != ring[:-1], True]  # drop each ring's closing point
    xy, ring = _drop_collinear(xy[~last], ring[~last], 0.1 * sliver)
    p = owner[ring]
    pts3 = fr.origin[p] + 0.5 * fr.sep[p][:, None] * fr.n_f[p] + xy[:, :1] * fr.u[p] + xy[:, 1:2] * fr.v[p]
    split = np.flatnonzero(np.diff(ring)) + 1
    return Regions(owner, shapely.area(pieces), np.split(pts3, split))
