"""Preset direction sets: "planar3", "tetra4", "octa6", "sphereN" / an integer K.

All presets return a (K, 3) float array of unit vectors, deterministically.

"sphereN" spreads N directions evenly: a Fibonacci spiral relaxed by Coulomb repulsion on the
sphere, then turned by a fixed generic rotation.  For some N the relaxed optimum has coplanar
hull vertices (N = 8 relaxes to a square antiprism with two square faces).  A square face of
the hull leaves the contact graph flexible (its edges can be rescaled independently, a
"parallel redrawing"), and then no interface between neighbouring cones can lock the
assembly.  So the relaxation length is the first of 200, 100, 50, 20, 0 steps whose hull has
no two adjacent facets within 8 degrees of coplanar (else the one with the largest such angle).
"""

from __future__ import annotations

import re

import numpy as np
from scipy.spatial import ConvexHull

from core.errors import InputError

MIN_FACET_DEG = 8.0
_PRESET_NAMES = "planar3, tetra4, octa6, sphereN (N >= 2, e.g. sphere9) or an integer K >= 2"


def _rotation(seed_angles=(0.3, 0.7, 1.1)) -> np.ndarray:
    a, b, c = seed_angles
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rx = np.array([[1, 0, 0], [0, np.cos(c), -np.sin(c)], [0, np.sin(c), np.cos(c)]])
    return rz @ ry @ rx


def fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(np.maximum(0.0, 1 - z * z))
    phi = np.pi * (3 - np.sqrt(5)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _repel(p: np.ndarray, steps: int = 200, step: float = 0.05) -> np.ndarray:
    p = p.copy()
    n = len(p)
    for _ in range(steps):
        diff = p[:, None, :] - p[None, :, :]
        d2 = np.sum(diff * diff, axis=2) + np.eye(n)
        force = (diff / d2[:, :, None] ** 1.5).sum(axis=1)
        force -= np.sum(force * p, axis=1, keepdims=True) * p  # tangential part
        fmax = np.linalg.norm(force, axis=1).max()
        if fmax == 0:
            break
        p += step * force / fmax / np.sqrt(n)
        p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p


def min_facet_angle(points: np.ndarray) -> float:
    """Smallest angle (radians) between the normals of two adjacent hull facets (0 = coplanar)."""
    if len(points) < 4:
        return np.pi
    hull = ConvexHull(points)
    normals = hull.equations[:, :3]
    best = np.pi
    for f, neigh in enumerate(hull.neighbors):
        for g in neigh:
            if g > f:
                c = np.clip(normals[f] @ normals[g], -1.0, 1.0)
                best = min(best, float(np.arccos(c)))
    return best


def spread_directions(n: int) -> np.ndarray:
    """n unit vectors spread evenly on the sphere (see module docstring)."""
    if n < 2:
        raise InputError(f"an assembly needs at least 2 parts, got {n}")
    if n == 2:
        return np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    if n == 3:
        return _planar(3)
    best, best_angle = None, -1.0
    for steps in (200, 100, 50, 20, 0):
        p = _repel(fibonacci_sphere(n), steps=steps)
        angle = min_facet_angle(p)
        if angle >= np.radians(MIN_FACET_DEG):
            best = p
            break
        if angle > best_angle:
            best, best_angle = p, angle
    p = best
    return p @ _rotation().T


def _planar(n: int) -> np.ndarray:
    a = 2 * np.pi * np.arange(n) / n
    return np.column_stack([np.cos(a), np.sin(a), np.zeros(n)])


def preset_directions(name) -> np.ndarray:
    """Directions for a preset name or an integer part count (see module docstring)."""
    if isinstance(name, (int, np.integer)) and not isinstance(name, bool):
        return spread_directions(int(name))
    if not isinstance(name, str):
        raise InputError(f"unknown direction preset {name!r}; choose {_PRESET_NAMES}")
    key = name.strip().lower()
    if key == "planar3":
        return _planar(3)
    if key == "tetra4":
        return np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float) / np.sqrt(3)
    if key == "octa6":
        return np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    m = re.fullmatch(r"(?:sphere)?(\d+)", key)
    if m:
        return spread_directions(int(m.group(1)))
    raise InputError(f"unknown direction preset {name!r}; choose {_PRESET_NAMES}")
