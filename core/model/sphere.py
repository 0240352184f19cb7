"""The reference sphere (centre C, radius R) of the initialization stage.

Rule (our decision; the paper only says "a sphere inside the shape"):

* Inscribed distance D(x) = distance from x to the shape's surface for x inside (0 outside).
* Centre C = argmax over x of  S(x) = D(x) - 0.2 * |x - centroid|,  the deepest point near the
  volume centroid: the 0.2 weight keeps C near the middle when the depth is nearly flat (a box,
  a long beam), and picks the tube point nearest the hole's centre for a torus, where the
  centroid itself lies outside the shape.  Found on a 14^3 grid over the bounding box, then
  polished by Nelder-Mead; ties go to the first grid point (deterministic).
* Radius R = 0.5 * D(C): every cone apex region within R of C is at least R from the surface,
  so the cuts near C (where all parts meet) stay well inside and the junction is thick.
* Override: give `center` (and optionally `radius`); a given sphere must lie inside the shape
  (D(center) >= radius), otherwise InputError.  Without a radius the rule's 0.5 * D(center) is used.
* A centre in a hole: a centre outside the solid but inside its bounding box (a ring's hole, where
  its centroid lies) is accepted when the sphere does not touch the solid; its default radius is
  0.5 x the distance to the surface.  The cones then meet in the hole: no junction is cut, and a
  part whose cone misses the material is refused by the realization (docs/design.md section 7,
  "A cone centre in the hole").
* Refused (InputError) when the best depth is below 1e-3 of the bounding-box diagonal: the
  shape is too thin to host a junction of cones.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from core.errors import InputError
from core.model.interface import ReferenceSphere
from core.model.shape_probe import ShapeProbe

CENTROID_WEIGHT = 0.2
RADIUS_FRACTION = 0.5
GRID = 14
MIN_DEPTH_FRACTION = 1e-3


def inscribed_depth(probe: ShapeProbe, points) -> np.ndarray:
    """D(x) (mm): distance to the surface for inside points, 0 outside."""
    return np.maximum(-probe.signed_distance(points), 0.0)


def rule_score(probe: ShapeProbe, points: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """S(x) = D(x) - CENTROID_WEIGHT |x - centroid| of points whose depth D is given (mm)."""
    return depth - CENTROID_WEIGHT * np.linalg.norm(points - probe.centroid, axis=1)


def candidate_centres(probe: ShapeProbe, n: int = GRID) -> tuple[np.ndarray, np.ndarray]:
    """Grid points inside the shape and their score S(x) (see module docstring), best first."""
    lo, hi = probe.bbox
    axes = [np.linspace(lo[d], hi[d], n + 2)[1:-1] for d in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    depth = inscribed_depth(probe, grid)
    inside = depth > 0
    pts, depth = grid[inside], depth[inside]
    score = rule_score(probe, pts, depth)
    order = np.argsort(-score, kind="stable")
    return pts[order], score[order]


def reference_sphere(probe: ShapeProbe, center=None, radius: float | None = None) -> ReferenceSphere:
    """The reference sphere by the module's rule, or the user's override (checked to fit)."""
    if center is not None:
        c = np.asarray(center, dtype=float).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InputError(f"sphere centre must be three finite numbers, got {center!r}")
        depth = float(inscribed_depth(probe, c[None])[0])
        if depth <= 0:
            return _hole_sphere(probe, c, radius)
        return _fitted(c, radius, depth, "does not fit in the shape", " or move the centre inward")
    if radius is not None:
        raise InputError("a sphere radius was given without a centre; give both, or neither to use the rule")
    hit = _RULE_CACHE.get(id(probe))
    if hit is None or hit[0] is not probe:
        if len(_RULE_CACHE) >= 4:
            _RULE_CACHE.pop(next(iter(_RULE_CACHE)))
        hit = _RULE_CACHE[id(probe)] = (probe, _rule_sphere(probe))
    return ReferenceSphere(hit[1].center.copy(), hit[1].radius)


def in_hole(probe: ShapeProbe, c) -> bool:
    """Is the point c (mm) outside the solid but inside its bounding box (in a hole or a cavity of it)?"""
    c = np.asarray(c, dtype=float)
    lo, hi = probe.bbox
    return bool(np.all(c > lo) and np.all(c < hi) and float(probe.signed_distance(c[None])[0]) > 0)


def _hole_sphere(probe: ShapeProbe, c: np.ndarray, radius) -> ReferenceSphere:
    """The override sphere around a centre c outside the solid: accepted in a hole (inside the bounding
    box, the sphere clear of the solid), else InputError."""
    if not in_hole(probe, c):
        raise InputError(
            f"the sphere centre {c.tolist()} lies outside the shape; put it inside the solid (or in a hole of it)"
        )
    gap = float(probe.signed_distance(c[None])[0])
    return _fitted(c, radius, gap, "in a hole of the shape touches it")


def _fitted(c: np.ndarray, radius, room: float, clash: str, hint: str = "") -> ReferenceSphere:
    """The sphere around c with the given radius (default RADIUS_FRACTION of room, the distance in mm from c
    to the surface), or InputError when the radius is not positive or reaches the surface (`clash` says how)."""
    r = RADIUS_FRACTION * room if radius is None else float(radius)
    if not np.isfinite(r) or r <= 0:
        raise InputError(f"sphere radius must be a positive number, got {radius!r}")
    if r > room * (1 + 1e-9):
        raise InputError(
            f"a sphere of radius {r:.4g} around {c.tolist()} {clash} (the surface is {room:.4g} away); "
            f"use a radius <= {room:.4g}{hint}"
        )
    return ReferenceSphere(c, r)


# probe id -> (probe, its rule sphere): the thin-aware centre search and the kinematic stage ask for the
# rule's sphere of the same probe (a Nelder-Mead over signed distances, 1-3 s); the probe is kept so its
# id is not reused while cached
_RULE_CACHE: dict[int, tuple[ShapeProbe, ReferenceSphere]] = {}


def _rule_sphere(probe: ShapeProbe) -> ReferenceSphere:
    """The module's rule: the best grid point refined by Nelder-Mead, radius RADIUS_FRACTION x its depth."""
    pts, score = candidate_centres(probe)
    if len(pts) == 0:
        raise InputError(
            "no point of the grid lies inside the shape: the shape is too thin or not closed; "
            "give a closed solid or a sphere centre"
        )

    def neg_score(x):
        d = inscribed_depth(probe, x[None])[0]
        return -(d - CENTROID_WEIGHT * np.linalg.norm(x - probe.centroid))

    start = pts[0]
    step = probe.diagonal / (GRID + 1)
    simplex = np.vstack([start, start + np.diag([step * 0.5] * 3)])
    res = minimize(
        neg_score,
        start,
        method="Nelder-Mead",
        options={
            "initial_simplex": simplex,
            "xatol": 1e-4 * probe.diagonal,
            "fatol": 1e-6 * probe.diagonal,
            "maxiter": 300,
        },
    )
    c = res.x if res.fun <= neg_score(start) else start
    depth = float(inscribed_depth(probe, c[None])[0])
    if depth < MIN_DEPTH_FRACTION * probe.diagonal:
        raise InputError(
            f"the shape is too thin for a reference sphere (deepest point {depth:.3g} from the "
            "surface); give a thicker solid"
        )
    return ReferenceSphere(c, RADIUS_FRACTION * depth)
