"""Cone planes moved onto the input's concave edges (docs/design.md section 7, "Cone planes onto concave
edges").  Lengths in mm.

A beam node's cone plane that crosses a beam's flat face a few mm beside the concave edge where the beam
meets its neighbour leaves a wedge along the whole width of the beam (joint_post4 around the sphere rule's
centre (2.6, 2.6, 2.5): the plane x + z = 5.1 meets the +x beam's underside at x = 20.1, 5.1 mm beyond
the edge x = 15, a 45 degree wedge 30 mm long on the lower post part, 4 % of its area with its twin on
the +y beam).  Through the concave edge itself the plane splits the 270 degrees of material there into
two obtuse angles: no wedge.  Every cone plane passes through the centre C with a fixed normal, so
n_ij . C = n_ij . e moves Pi_ij onto an edge e parallel to it; the centre that does this for every
plane with such an edge within REACH_TAU x tau is the least-squares solution nearest the old centre.
Moving C moves the other planes too, onto or off other edges, so the planes are matched again around the
new centre (at most MAX_ROUNDS times).  The caller keeps the result only when the bare cone faces around
it keep the thin rule.
"""

from __future__ import annotations

import numpy as np

from core.model.cones import ConePartition
from core.model.shape_probe import ShapeProbe

MAX_EDGES = 400  # straight edges of a model of beams and boards; a mesh solid's triangle edges are no features
REACH_TAU = 2.0  # a plane this many tau from a parallel concave edge is moved onto it
PARALLEL = 1e-6  # |edge direction . plane normal| below this: the edge is parallel to the plane
MAX_ROUNDS = 3
_ALONG = np.linspace(0.05, 0.95, 7)  # points along an edge tested for lying on a cone face


def concave_edges(solid, probe: ShapeProbe, tau: float) -> np.ndarray | None:
    """(E, 2, 3) end points of the solid's straight edges at least tau long where the material turns
    through more than 180 degrees (six of eight points around the edge's middle inside); None when the
    solid has more than MAX_EDGES straight edges."""
    import build123d as bd

    lines = [e for e in solid.edges() if e.geom_type == bd.GeomType.LINE]
    if len(lines) > MAX_EDGES:
        return None
    seg = np.array([[tuple(e.start_point()), tuple(e.end_point())] for e in lines], dtype=float).reshape(-1, 2, 3)
    seg = seg[np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1) >= tau]
    if not len(seg):
        return seg
    d = seg[:, 1] - seg[:, 0]
    d /= np.linalg.norm(d, axis=1)[:, None]
    a = np.eye(3)[np.argmin(np.abs(d), axis=1)]
    u = np.cross(d, a)
    u /= np.linalg.norm(u, axis=1)[:, None]
    v = np.cross(d, u)
    ang = np.linspace(0, 2 * np.pi, 8, endpoint=False) + np.pi / 8  # never along a face of a right angle
    r = 0.25 * tau
    ring = r * (np.cos(ang)[None, :, None] * u[:, None] + np.sin(ang)[None, :, None] * v[:, None])
    pts = seg.mean(axis=1)[:, None] + ring  # (E, 8, 3)
    inside = probe.contains(pts.reshape(-1, 3)).reshape(len(seg), 8)
    return seg[inside.sum(axis=1) >= 6]


def _on_face(part: ConePartition, i: int, j: int, pts: np.ndarray, centre: np.ndarray) -> bool:
    """Does any of pts, projected onto Pi_ij through `centre`, lie on the cone face between F_i and F_j?"""
    n = part.pair_normal(i, j)
    q = pts - ((pts - centre) @ n)[:, None] * n
    s = (q - centre) @ part.directions.T  # the partition's scores: a point belongs to the cone of its largest
    top = np.maximum(s[:, i], s[:, j])
    others = np.delete(s, [i, j], axis=1)
    return bool(np.any(others.max(axis=1, initial=-np.inf) <= top + 1e-9))


def _targets(part: ConePartition, edges: np.ndarray, centre: np.ndarray, reach: float) -> dict[int, float]:
    """Per pair index: the offset n_ij . e of the nearest concave edge parallel to Pi_ij within reach of the
    plane through `centre` whose points project onto the pair's face."""
    d = edges[:, 1] - edges[:, 0]
    d /= np.linalg.norm(d, axis=1)[:, None]
    out = {}
    for k, (i, j) in enumerate(part.pairs):
        n = part.pair_normal(i, j)
        off = edges[:, 0] @ n
        gap = np.abs(off - centre @ n)
        best = None
        for e in np.flatnonzero((np.abs(d @ n) <= PARALLEL) & (gap <= reach)):
            pts = edges[e, 0] + _ALONG[:, None] * (edges[e, 1] - edges[e, 0])
            if (best is None or gap[e] < gap[best]) and _on_face(part, i, j, pts, centre):
                best = e
        if best is not None:
            out[k] = float(off[best])
    return out


def snapped_centre(
    solid, probe: ShapeProbe, base: ConePartition, centre, tau: float
) -> tuple[np.ndarray | None, list[list[int]]]:
    """The centre nearest `centre` (mm) whose cone planes pass through the concave edges they run beside,
    and the pairs (1-based) it moved onto edges; (None, []) when no plane runs beside one, the solid has too
    many edges, or the new centre is not inside the solid."""
    edges = concave_edges(solid, probe, tau)
    if edges is None or not len(edges):
        return None, []
    c0 = np.asarray(centre, dtype=float)
    c, fixed = c0, {}
    for _ in range(MAX_ROUNDS):
        new = {k: t for k, t in _targets(base, edges, c, REACH_TAU * tau).items() if k not in fixed}
        if not new:
            break
        fixed.update(new)
        rows = sorted(fixed)
        normals = np.array([base.pair_normal(*base.pairs[k]) for k in rows])
        want = np.array([fixed[k] for k in rows])
        # the least change of c0 that puts every matched plane on its edge (minimum norm: lstsq on the change)
        c = c0 + np.linalg.lstsq(normals, want - normals @ c0, rcond=None)[0]
    if not fixed or not bool(probe.contains(c[None])[0]):
        return None, []
    c = np.where(np.abs(c) < 1e-12 * probe.diagonal, 0.0, c)  # the solve's round-off off an exact node
    return c, [[base.pairs[k][0] + 1, base.pairs[k][1] + 1] for k in sorted(fixed)]
