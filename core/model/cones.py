"""The cone partition of space around the reference-sphere centre, and its contact graph.

F_i = {x : (t_i - t_j) . (x - C) >= 0 for every j}.  F_i has an interior exactly when t_i is a
vertex of the convex hull of the directions; F_i and F_j share a 2-D face (they are
neighbours in the contact graph) exactly when some x on Pi_ij satisfies every other cone
inequality of i and j strictly, which one small LP per pair decides.

The medial slab M_ij is the part of F_i union F_j whose nearest cone plane is Pi_ij.  Each half
(M_ij inside F_i, M_ij inside F_j) is a convex polyhedral cone, so a convex tooth lies in
it iff all of its vertices do.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog


from core.errors import InputError


class DirectionsError(InputError):
    """The directions cannot define an assembly (NaN, repeated, all equal, or an empty cell)."""


ZERO_REL = 1e-9  # a direction shorter than this share of the largest is exactly zero (held)
ORDINARY_EXP = 20  # largest |component| outside [2^-20, 2^20]: rescaled by an exact power of two


def check_directions(directions) -> np.ndarray:
    """Validate a (K, 3) list of disassembly directions; returns them as a float array.

    Only relative motion matters, so sizes are judged by their ratios to the largest direction:
    a direction below ZERO_REL of it is snapped to exactly zero, which holds that part still (a
    tiny direction would only give an absurd speed ratio).  A set whose largest |component| is
    outside [2^-20, 2^20] is rescaled by a power of two (exact, every ratio kept) so no later norm
    overflows or underflows; ordinary sets are returned unchanged.
    """
    try:
        d = np.array(directions, dtype=float)
    except (TypeError, ValueError):
        raise DirectionsError("directions must be a list of [x, y, z] triples of numbers") from None
    if d.ndim != 2 or d.shape[1] != 3:
        raise DirectionsError(f"directions must be a list of [x, y, z] triples, got shape {d.shape}")
    k = len(d)
    if k < 2:
        raise DirectionsError(f"an assembly needs at least 2 parts, got {k} direction(s)")
    if not np.all(np.isfinite(d)):
        raise DirectionsError("directions contain NaN or infinite values")
    top = float(np.abs(d).max())
    if top == 0.0:
        raise DirectionsError(
            "every direction is zero, so no part moves; give the moving parts non-zero "
            "directions (a zero direction holds a part)"
        )
    exp = np.frexp(top)[1]
    if abs(exp) > ORDINARY_EXP:
        d = np.ldexp(d, -exp)
    u = d / np.abs(d).max()  # largest |component| 1: the norms below cannot overflow
    size = np.linalg.norm(u, axis=1)
    d[size < ZERO_REL * size.max()] = 0.0
    u = d / np.abs(d).max()
    ref = np.linalg.norm(u, axis=1).max()
    same = [[np.linalg.norm(u[a] - u[b]) <= ZERO_REL * ref for b in range(k)] for a in range(k)]
    if k > 2 and all(same[0]):
        raise DirectionsError(
            f"all {k} directions are the same, so the parts would move as one; give each part its own direction"
        )
    for a in range(k):
        for b in range(a + 1, k):
            if same[a][b]:
                raise DirectionsError(f"directions {a + 1} and {b + 1} are the same; parts would move together")
    return d


def held_parts(directions) -> list[bool]:
    """Per part: does it stay put?  True where the direction from check_directions is exactly zero."""
    return [not np.any(row) for row in np.asarray(directions, dtype=float).reshape(-1, 3)]


@dataclass
class ConePartition:
    """Cones F_i around centre C and their neighbour pairs (i < j)."""

    directions: np.ndarray
    center: np.ndarray
    pairs: list[tuple[int, int]]

    @property
    def n_parts(self) -> int:
        return len(self.directions)

    def pair_normal(self, i: int, j: int) -> np.ndarray:
        d = self.directions[i] - self.directions[j]
        return d / np.linalg.norm(d)

    def neighbours(self, i: int) -> list[int]:
        return [b if a == i else a for a, b in self.pairs if i in (a, b)]

    def cell_of(self, points) -> np.ndarray:
        """Index of the cone containing each point (ties go to the lower index)."""
        x = np.asarray(points, dtype=float).reshape(-1, 3) - self.center
        return np.argmax(x @ self.directions.T, axis=1)

    def plane_distances(self, i: int, points) -> dict[int, np.ndarray]:
        """Signed distance of points to Pi_ik for each neighbour k of i (>= 0 inside F_i)."""
        x = np.asarray(points, dtype=float).reshape(-1, 3) - self.center
        out = {}
        for k in self.neighbours(i):
            diff = self.directions[i] - self.directions[k]
            out[k] = x @ diff / np.linalg.norm(diff)
        return out

    def in_half_slab(self, i: int, j: int, points, tol: float = 0.0) -> np.ndarray:
        """True for points in F_i whose nearest cone plane of F_i is Pi_ij (the half of M_ij in F_i).

        tol (mm) loosens every inequality; use a small negative value to demand a margin.
        """
        dist = self.plane_distances(i, points)
        ok = np.ones(len(dist[j]), dtype=bool)
        for k, dk in dist.items():
            ok &= dk >= -tol
            if k != j:
                ok &= dist[j] <= dk + tol
        return ok


def _adjacent(directions: np.ndarray, i: int, j: int) -> bool:
    """Do F_i and F_j share a 2-D face?  max s with every other inequality >= s on Pi_ij."""
    k_all = [k for k in range(len(directions)) if k not in (i, j)]
    scale = np.abs(directions).max()
    d = directions / scale
    n = 3
    if not k_all:
        return True
    # variables (x, s); minimise -s
    a_ub = []
    for k in k_all:
        for p in (i, j):
            a_ub.append(np.append(-(d[p] - d[k]), 1.0))
    a_eq = [np.append(d[i] - d[j], 0.0)]
    res = linprog(
        np.append(np.zeros(n), -1.0),
        A_ub=np.array(a_ub),
        b_ub=np.zeros(len(a_ub)),
        A_eq=np.array(a_eq),
        b_eq=[0.0],
        bounds=[(-1, 1)] * n + [(None, 1)],
        method="highs-ds",
    )
    return res.status == 0 and -res.fun > 1e-9


def _cell_nonempty(directions: np.ndarray, i: int) -> bool:
    scale = np.abs(directions).max()
    d = directions / scale
    rows = [np.append(-(d[i] - d[k]), 1.0) for k in range(len(d)) if k != i]
    res = linprog(
        np.append(np.zeros(3), -1.0),
        A_ub=np.array(rows),
        b_ub=np.zeros(len(rows)),
        bounds=[(-1, 1)] * 3 + [(None, 1)],
        method="highs-ds",
    )
    return res.status == 0 and -res.fun > 1e-9


def has_cell(directions, i: int) -> bool:
    """Does the cone F_i have an interior (is t_i a vertex of the directions' convex hull)?"""
    return _cell_nonempty(check_directions(directions), i)


def cone_partition(directions, center) -> ConePartition:
    """Partition space into the cones F_i and find the neighbouring pairs.

    Raises DirectionsError when a direction lies inside the convex hull of the others
    (its cone would be empty).
    """
    d = check_directions(directions)
    pairs = _neighbour_pairs(np.ascontiguousarray(d, dtype=float).tobytes(), len(d))
    return ConePartition(d, np.asarray(center, dtype=float).reshape(3), list(pairs))


@functools.lru_cache(maxsize=8)
def _neighbour_pairs(key: bytes, k: int) -> tuple[tuple[int, int], ...]:
    """The neighbouring pairs of the K checked directions in `key` (their float64 bytes); DirectionsError
    when a cone is empty.  They do not depend on the centre: cached, since the thin-aware centre search,
    the kinematic stage and every realization partition around the same directions (one LP per pair,
    about 0.1 s each for K = 6)."""
    d = np.frombuffer(key, dtype=float).reshape(k, 3)
    for i in range(len(d)):
        if not _cell_nonempty(d, i):
            if not d[i].any():
                raise DirectionsError(
                    f"part {i + 1} is held (zero direction) but lies inside the convex hull of the other "
                    "directions, so the cone partition gives it no region; give the joint as members with this one "
                    "held (core.design([post, beam, ...]), a held-node partition) or put the other directions "
                    "on one side of a plane through the origin"
                )
            raise DirectionsError(
                f"direction {i + 1} lies inside the convex hull of the others, so part {i + 1} would get no "
                "region; move it outward or change its magnitude"
            )
    return tuple((i, j) for i in range(len(d)) for j in range(i + 1, len(d)) if _adjacent(d, i, j))


def boundary_arc(part: ConePartition, i: int, j: int, n_samples: int = 0):
    """The arc gamma_ij = unit sphere around C  intersected with F_i and F_j, on the plane Pi_ij.

    Returns (u, v, phi0, phi1): an orthonormal basis (u, v) of Pi_ij and the angular interval
    [phi0, phi1] (radians, phi1 - phi0 <= 2 pi) of directions cos(phi) u + sin(phi) v that lie
    in both cones.  The full circle (K = 2) is (0, 2 pi).
    """
    n = part.pair_normal(i, j)
    helper = np.eye(3)[np.argmin(np.abs(n))]
    u = np.cross(n, helper)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    lo, hi = 0.0, 2 * np.pi
    # each other cone inequality a cos(phi) + b sin(phi) >= 0 is a half circle centred at atan2(b, a)
    intervals = []
    for k in range(part.n_parts):
        if k in (i, j):
            continue
        for p in (i, j):
            w = part.directions[p] - part.directions[k]
            a, b = w @ u, w @ v
            if np.hypot(a, b) < 1e-12 * np.linalg.norm(w):
                continue  # w parallel to n_ij: the inequality holds all over Pi_ij
            c = np.arctan2(b, a)
            intervals.append((c - np.pi / 2, c + np.pi / 2))
    if not intervals:
        return u, v, lo, hi
    # intersect half circles: start from the first, intersect the rest on the unwrapped line
    start, end = intervals[0]
    for a0, a1 in intervals[1:]:
        # shift [a0, a1] by 2 pi multiples to overlap [start, end] best
        best = None
        for shift in (-2 * np.pi, 0.0, 2 * np.pi):
            s, e = max(start, a0 + shift), min(end, a1 + shift)
            if e > s and (best is None or e - s > best[1] - best[0]):
                best = (s, e)
        if best is None:
            raise DirectionsError(f"parts {i + 1} and {j + 1} share no boundary arc")
        start, end = best
    return u, v, start, end
