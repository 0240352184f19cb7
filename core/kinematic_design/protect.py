"""Protected regions: places the user wants kept free of cuts (the paper's user guidance, Eq. 7).

A region is a sphere or an axis-aligned box (mm).  Accepted inputs, per region:
  [x, y, z]                        a point: a sphere of radius POINT_RADIUS * bounding-box diagonal
  [x, y, z, r]                     a sphere
  {"center": [x, y, z], "radius": r}
  {"min": [x, y, z], "max": [x, y, z]}

Measure: the interface *area* (mm^2) inside each region and inside the shape -- cone-plane faces
(minus tooth bases) plus the walls and caps of teeth -- integrated on a grid of GRID x GRID points
per face patch.  The paper penalizes interface length on its 2-D curves; our interfaces are surfaces,
so their area plays that role.  Penalty (Eq. 7, L2): sum over regions of (area / R^2)^2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.errors import InputError

POINT_RADIUS = 0.05
GRID = 16


@dataclass
class Region:
    kind: str  # "sphere" or "box"
    a: np.ndarray  # centre (sphere) or min corner (box)
    b: np.ndarray | float  # radius (sphere) or max corner (box)

    def contains(self, pts: np.ndarray) -> np.ndarray:
        if self.kind == "sphere":
            return np.linalg.norm(pts - self.a, axis=1) <= self.b
        return np.all((pts >= self.a) & (pts <= self.b), axis=1)

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        if self.kind == "sphere":
            return self.a, float(self.b)
        return 0.5 * (self.a + self.b), 0.5 * float(np.linalg.norm(self.b - self.a))

    def to_dict(self) -> dict[str, Any]:
        if self.kind == "sphere":
            return {"center": self.a.tolist(), "radius": float(self.b)}
        return {"min": self.a.tolist(), "max": np.asarray(self.b).tolist()}


def _finite3(x, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"protected region: {what} must be three finite numbers, got {x!r}")
    return a


def parse_regions(protect, diagonal: float) -> list[Region]:
    """Regions from the user's list (see module docstring); InputError on anything else."""
    if protect is None:
        return []
    if isinstance(protect, dict) or (
        np.ndim(protect) == 1 and len(protect) in (3, 4) and all(np.isscalar(v) for v in protect)
    ):
        protect = [protect]
    out = []
    for item in protect:
        if isinstance(item, Region):
            out.append(item)
        elif isinstance(item, dict):
            if "center" in item:
                r = float(item.get("radius", POINT_RADIUS * diagonal))
                if not np.isfinite(r) or r <= 0:
                    raise InputError(f"protected region: radius must be positive, got {item.get('radius')!r}")
                out.append(Region("sphere", _finite3(item["center"], "center"), r))
            elif "min" in item and "max" in item:
                lo, hi = _finite3(item["min"], "min"), _finite3(item["max"], "max")
                if np.any(hi <= lo):
                    raise InputError(f"protected box: max must exceed min on every axis, got {item!r}")
                out.append(Region("box", lo, hi))
            else:
                raise InputError(f"protected region {item!r}: give center (+ radius) or min and max")
        else:
            a = np.asarray(item, dtype=float).reshape(-1)
            if a.shape == (3,):
                out.append(Region("sphere", _finite3(a, "point"), POINT_RADIUS * diagonal))
            elif a.shape == (4,) and np.all(np.isfinite(a)) and a[3] > 0:
                out.append(Region("sphere", a[:3], float(a[3])))
            else:
                raise InputError(
                    f"protected region {item!r}: give [x, y, z], [x, y, z, r], a center/radius or a min/max box"
                )
    return out


def _grid_on_rect(origin, e1, e2, n=GRID):
    """Cell centres of an n x n grid on the parallelogram origin + [0,1] e1 + [0,1] e2, and the cell area."""
    s = (np.arange(n) + 0.5) / n
    a, b = np.meshgrid(s, s, indexing="ij")
    pts = origin + a.reshape(-1, 1) * e1 + b.reshape(-1, 1) * e2
    return pts, float(np.linalg.norm(np.cross(e1, e2))) / (n * n)


def plane_area(ctx, regions: list[Region], pair: int, tooth_bases: list[tuple] = ()) -> np.ndarray:
    """Area (mm^2) of the cone face of `pair` inside the shape and each region, minus tooth bases."""
    f = ctx.frames[pair]
    d = ctx.partition.directions
    out = np.zeros(len(regions))
    for r_idx, reg in enumerate(regions):
        c, rr = reg.bounding_sphere()
        h = (c - ctx.center) @ f.normal
        if abs(h) >= rr:
            continue
        rad = np.sqrt(rr * rr - h * h)
        foot = c - h * f.normal
        pts, cell = _grid_on_rect(foot - rad * (f.u + f.v), 2 * rad * f.u, 2 * rad * f.v, 2 * GRID)
        keep = reg.contains(pts)
        x = pts - ctx.center
        for k in range(ctx.n_parts):
            if k not in (f.i, f.j):
                keep &= (x @ (d[f.i] - d[k]) >= 0) & (x @ (d[f.j] - d[k]) >= 0)
        for bc, bu, bv, hu, hv in tooth_bases:
            rel = pts - bc
            keep &= ~((np.abs(rel @ bu) <= hu) & (np.abs(rel @ bv) <= hv))
        if keep.any():
            keep[keep] = ctx.probe.contains(pts[keep])
        out[r_idx] = keep.sum() * cell
    return out


def teeth_area(ctx, regions: list[Region], batch) -> np.ndarray:
    """(S, n_regions) area (mm^2) of each tooth's walls and cap inside the shape and each region."""
    S = len(batch)
    out = np.zeros((S, len(regions)))
    if S == 0 or not regions:
        return out
    verts = ctx.vertices(batch)
    bc = verts.mean(axis=1)
    br = np.linalg.norm(verts - bc[:, None, :], axis=2).max(axis=1)
    for r_idx, reg in enumerate(regions):
        c, rr = reg.bounding_sphere()
        near = np.nonzero(np.linalg.norm(bc - c, axis=1) < br + rr)[0]
        for s in near:
            v = verts[s]
            # walls: base edge k -> k+1 swept by depth; cap: the far rectangle
            patches = [(v[k], v[(k + 1) % 4] - v[k], v[k + 4] - v[k]) for k in range(4)]
            patches.append((v[4], v[5] - v[4], v[7] - v[4]))
            area = 0.0
            for o, e1, e2 in patches:
                pts, cell = _grid_on_rect(o, e1, e2)
                keep = reg.contains(pts)
                if keep.any():
                    keep[keep] = ctx.probe.contains(pts[keep])
                area += keep.sum() * cell
            out[s, r_idx] = area
    return out


def design_area(ctx, regions: list[Region], batch) -> np.ndarray:
    """Per-region interface area (mm^2) of a whole design (cone faces minus tooth bases, plus teeth)."""
    if not regions:
        return np.zeros(0)
    total = teeth_area(ctx, regions, batch).sum(axis=0)
    for p in range(ctx.n_pairs):
        sel = np.nonzero(batch.pair == p)[0]
        bases = [(batch.center[s], batch.axis_u[s], batch.axis_v[s], batch.half_u[s], batch.half_v[s]) for s in sel]
        total += plane_area(ctx, regions, p, bases)
    return total


def penalty(areas: np.ndarray, radius: float) -> float:
    """Eq. 7's L2 penalty on interface amount inside protected regions (dimensionless)."""
    if len(areas) == 0:
        return 0.0
    return float(np.sum((np.asarray(areas) / radius**2) ** 2))
