"""Distance from a point to a tooth's prism, in closed form (mm).

A tooth's prism (core.model.interface.Tooth.vertices) is a parallelepiped: 4 base corners
c +- hu u +- hv v and the same swept by depth along the pair normal.  The thin repairs and the
dihedral repair ask which tooth lies near a point; building each prism as a B-rep for
BRepExtrema took 20 ms per tooth (2.7 s of the bunny demo's pre-screen repairs).
"""

from __future__ import annotations

import numpy as np

from core.model.shape_probe import _closest_points_on_triangles

# the 6 faces of the prism as corner indices (base 0-3, cap 4-7 above them), two triangles each
_QUADS = ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))
_TRIS = np.array([t for a, b, c, d in _QUADS for t in ((a, b, c), (a, c, d))])


def prism_distance(corners: np.ndarray, point: np.ndarray) -> float:
    """Euclidean distance (mm) from point to the solid parallelepiped with these 8 corners (0 inside)."""
    x = np.asarray(corners, dtype=float).reshape(8, 3)
    p = np.asarray(point, dtype=float).reshape(3)
    edges = np.column_stack([x[1] - x[0], x[3] - x[0], x[4] - x[0]])  # the three edge vectors at corner 0
    scale = float(np.prod(np.linalg.norm(edges, axis=0)))
    if abs(np.linalg.det(edges)) > 1e-12 * scale:  # a flat prism has no inside: its faces decide
        coords = np.linalg.solve(edges, p - x[0])
        if np.all((coords >= 0) & (coords <= 1)):
            return 0.0
    tri = x[_TRIS]
    q, _ = _closest_points_on_triangles(np.tile(p, (len(tri), 1)), tri[:, 0], tri[:, 1], tri[:, 2])
    return float(np.linalg.norm(q - p, axis=1).min())
