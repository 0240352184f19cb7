"""Translation rigidity of a contact graph: how many translation motions keep every contact sliding.

A contact between parts i and j whose faces all slide under the target motion forces the relative
velocity v_i - v_j to be parallel to t_i - t_j (two linear rows: its components along two unit vectors
perpendicular to t_i - t_j).  The target motion v = t always satisfies them; the graph is rigid when
it is the only one up to scale: translation DOF 1.  The graph's edges need not be cone neighbours: a
held part (t = 0) in contact with beam i forces v_i parallel to t_i (a mortise), and opposite members
layered through a centre can touch (issue 15: partitions beyond cones).
"""

from __future__ import annotations

import numpy as np

RANK_TOL = 1e-9  # singular values below this share of the largest are zero


def _perpendicular_pair(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to d and to each other."""
    n = d / np.linalg.norm(d)
    a = np.cross(n, np.eye(3)[np.argmin(np.abs(n))])
    a /= np.linalg.norm(a)
    return a, np.cross(n, a)


def translation_dof(directions, edges) -> int:
    """Dimension of the translation motions (part velocities modulo a common translation) under which
    every edge (i, j) of the contact graph has v_i - v_j parallel to t_i - t_j.

    directions: (K, 3) target directions (a zero row is a held part); edges: pairs (i, j), 0-based, with
    t_i != t_j.  1 means rigid (only the target motion, scaled); more means independent motions remain.
    """
    t = np.asarray(directions, dtype=float).reshape(-1, 3)
    k = len(t)
    n = 3 * (k - 1)  # the last part fixed: velocities relative to it
    rows = []
    for i, j in edges:
        if not (0 <= i < k and 0 <= j < k) or i == j:
            raise ValueError(f"edge ({i}, {j}) is not a pair of distinct parts among {k}")
        diff = t[i] - t[j]
        if not np.linalg.norm(diff) > 0:
            raise ValueError(f"parts {i + 1} and {j + 1} have the same direction: no sliding contact can join them")
        for vec in _perpendicular_pair(diff):
            r = np.zeros(3 * k)
            r[3 * i : 3 * i + 3] += vec
            r[3 * j : 3 * j + 3] -= vec
            rows.append(r[:n])
    if not rows:
        return n
    s = np.linalg.svd(np.array(rows), compute_uv=False)
    return n - int(np.sum(s > RANK_TOL * s[0]))
