"""The axis of a body of revolution (docs/design.md section 7, "Cone centres chosen against thin material").

A cone plane through the axis of a bowl, a cup or a vase is a meridian plane: it meets the surface square
everywhere, so it leaves no thin strip along its cut.  The thin-aware centre search therefore tries
centres on that axis first when the input has one.

Detection, on the probe's closed triangle mesh:

* the volume's second moments about the centroid (exact for the mesh: sum over the tetrahedra from the
  origin), whose principal axes a body of revolution has with two equal moments (within EQUAL_MOMENTS
  of the largest) and a third one apart (a sphere or a cube has three equal ones: no axis is singled out);
* checked on the surface: mesh vertices, turned about the candidate axis by a few angles
  that are no fraction of a full turn with a small denominator, must stay on the surface (99 % of them
  within ON_SURFACE of the diagonal, a few times the tessellation's deflection).  A square prism or a
  three-legged stool has two equal moments too and fails here.

Cheap on any input (one pass over the triangles; the surface test only when two moments are equal).
Lengths in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.model.shape_probe import ShapeProbe

EQUAL_MOMENTS = 0.01  # two principal moments closer than this share of the largest count as equal
ON_SURFACE = 0.004  # a turned surface point must lie this share of the diagonal from the surface at most,
ON_SURFACE_SHARE = 0.99  # this share of them: a coarse spot of the tessellation (the vase's spline side: 0.67 mm
# where 0.63 is allowed, its 99th percentile 0.47) is no lack of symmetry, a lug on 6 % of the vertices is
TURNS = (0.9, 2.3, 4.1)  # test angles (rad): irrational shares of a turn, so no n-fold symmetry passes
SURFACE_POINTS = 400  # mesh vertices tested (fixed seed)


@dataclass(frozen=True)
class RevolutionAxis:
    """The axis {point + t * direction} (mm; direction a unit vector, sign arbitrary)."""

    point: np.ndarray
    direction: np.ndarray


def second_moments(probe: ShapeProbe) -> np.ndarray:
    """(3, 3) integral of (x - c)(x - c)^T over the solid (mm^5), c its centroid: per tetrahedron
    (0, a, b, c) of signed volume V, V / 20 x (a a^T + b b^T + c c^T + s s^T), s = a + b + c."""
    tri = probe.vertices[probe.faces]
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    s = tri.sum(axis=1)
    outer = np.einsum("tki,tkj->tij", tri, tri) + np.einsum("ti,tj->tij", s, s)
    m = (vol[:, None, None] * outer).sum(axis=0) / 20.0
    c = np.asarray(probe.centroid, dtype=float)
    return m - probe.volume * np.outer(c, c)


def _turned(points: np.ndarray, axis: RevolutionAxis, angle: float) -> np.ndarray:
    """points turned by `angle` (rad) about the axis (Rodrigues)."""
    k = axis.direction
    p = points - axis.point
    cos, sin = np.cos(angle), np.sin(angle)
    return axis.point + p * cos + np.cross(k, p) * sin + np.outer(p @ k, k) * (1.0 - cos)


def _surface_points(probe: ShapeProbe, n: int) -> np.ndarray:
    """Up to n of the mesh's vertices (fixed seed): they lie on the true surface, so a turned one lies
    within the tessellation's deflection of the mesh when the surface is one of revolution (a point inside a
    triangle would add the chord's sagitta twice)."""
    v = probe.vertices
    if len(v) <= n:
        return v
    return v[np.random.default_rng(0).choice(len(v), size=n, replace=False)]


def revolution_axis(probe: ShapeProbe) -> RevolutionAxis | None:
    """The input's axis of revolution (see the module docstring), or None when it has none."""
    moments, vectors = np.linalg.eigh(second_moments(probe))
    tol = EQUAL_MOMENTS * float(moments.max())
    gaps = np.diff(moments)  # ascending: the odd one out is the first or the last
    if gaps.min() > tol or gaps.max() <= tol:
        return None
    odd = 0 if gaps[0] > tol else 2
    axis = RevolutionAxis(np.asarray(probe.centroid, dtype=float), vectors[:, odd] / np.linalg.norm(vectors[:, odd]))
    pts = _surface_points(probe, SURFACE_POINTS)
    cap = 4.0 * ON_SURFACE * probe.diagonal
    for angle in TURNS:
        off = np.abs(probe.signed_distance(_turned(pts, axis, angle), cap=cap))
        if float(np.quantile(off, ON_SURFACE_SHARE)) > ON_SURFACE * probe.diagonal:
            return None
    return axis
