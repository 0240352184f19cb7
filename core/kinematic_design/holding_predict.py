"""How a kinematic candidate will hold by its faces, predicted from its interface model alone (issue #10
item 7, "rank candidates by them"): no B-rep, only the cone planes, the tooth prisms and the shape probe.
Lengths mm, areas mm^2.

Per neighbouring pair (i, j) the realized parts touch on (docs/design.md section 15):

* the cone face: the points of Pi_ij inside the shape that lie in both closed cones F_i and F_j
  (on Pi_ij, x is in F_j exactly when it is in F_i), minus the tooth footprints: separating;
* each tooth's cap (its rectangle moved by depth along the sweep), where inside the shape: separating;
* each tooth's four side walls, where inside the shape: sliding (they contain n_ij, the relative motion).

The teeth are taken as the realization builds them (core.realize.primitives.build_primitives): with a
clearance c the tooth shrinks by c/2 and its hole grows by c/2, and with rounded footprint corners (cnc3:
radius R - C/2, so the pocket gets R and the tooth R - C) only the walls' straight sides are planar
contact; the rounds are curved and the contact classification (core.fabrication.holding) leaves them out.
A cnc3 tooth of the minimum width 2R + C thus slides on its long walls only (joint_corner: 16.1 %
predicted, 15.3 % measured; the square-tooth model said 22.6 %).

All are sampled on square grids of spacing SPACING_FRACTION x the probe's bounding-box diagonal (cell
centres, probe.contains); a HoldingPredictor keeps each cone face's samples, which every candidate of one
partition shares, so a further candidate costs only its teeth's samples.  The prediction ignores the
realization's repairs (half-slab shrinks, thin repairs, dihedral drops) and default-mode fillets;
tests/test_holding_predict.py and bench/bench_sliding.py measure the share against the final B-rep.

The predicted section is the narrowest planar wall a built tooth inside the shape keeps (`tooth_section`:
the straight side between its corner rounds, or its depth, less the clearance): the width the holding
measure reports for it, and the one the cnc3 rule holds to >= 2R (core.process.wall_contact).  `as_section()` has the keys of
core.fabrication.holding.holding_section that its `holding_key` reads, so predicted and measured designs
rank by the same rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.fabrication.holding import holding_key
from core.model.interface import InterfaceModel, PairInterface, Tooth
from core.model.shape_probe import ShapeProbe

# sample spacing / bounding-box diagonal (bowl 1.6 mm).  Sphere K=6: 1/100 gives 0.1700 against 0.1705
# at 1/250, in a quarter of the time (the cone faces' boundary cells dominate)
SPACING_FRACTION = 1.0 / 100.0


@dataclass
class PredictedInterface:
    """One neighbouring pair's predicted contact (parts 0-based, mm^2; min_section mm, None without teeth)."""

    parts: tuple[int, int]
    sliding_area: float
    separating_area: float
    min_section: float | None

    @property
    def area(self) -> float:
        return self.sliding_area + self.separating_area

    @property
    def sliding_share(self) -> float | None:
        return self.sliding_area / self.area if self.area > 0 else None


@dataclass
class PredictedHolding:
    """A candidate's predicted holding: its interfaces and the design's totals."""

    interfaces: list[PredictedInterface]
    spacing: float  # the sample spacing used (mm)

    @property
    def sliding_area(self) -> float:
        return float(sum(p.sliding_area for p in self.interfaces))

    @property
    def area(self) -> float:
        return float(sum(p.area for p in self.interfaces))

    @property
    def sliding_share(self) -> float | None:
        return self.sliding_area / self.area if self.area > 0 else None

    @property
    def min_section_width(self) -> float | None:
        sections = [p.min_section for p in self.interfaces if p.min_section is not None]
        return min(sections) if sections else None

    def as_section(self) -> dict[str, Any]:
        """The keys of holding_section's record this prediction can give (parts 1-based)."""
        shares = [p.sliding_share for p in self.interfaces if p.sliding_share is not None]
        return {
            "interfaces": [
                {
                    "parts": [p.parts[0] + 1, p.parts[1] + 1],
                    "area": p.area,
                    "sliding_area": p.sliding_area,
                    "sliding_share": p.sliding_share,
                    "min_section": p.min_section,
                }
                for p in self.interfaces
            ],
            "area": self.area,
            "sliding_area": self.sliding_area,
            "sliding_share": self.sliding_share,
            "min_sliding_share": min(shares) if shares else None,
            "min_section_width": self.min_section_width,
            "spacing": self.spacing,
            "unit": "mm, mm^2 (predicted from the interface model)",
        }


def _plane_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, a)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _rect_samples(origin, e1, len1: float, e2, len2: float, h: float) -> tuple[np.ndarray, float]:
    """Cell centres of the rectangle origin + [0, len1] e1 + [0, len2] e2 on a grid of about h, and the
    area of one cell (mm^2)."""
    n1, n2 = max(int(np.ceil(len1 / h)), 1), max(int(np.ceil(len2 / h)), 1)
    a = (np.arange(n1) + 0.5) * (len1 / n1)
    b = (np.arange(n2) + 0.5) * (len2 / n2)
    pts = origin + a[:, None, None] * e1 + b[None, :, None] * e2
    return pts.reshape(-1, 3), (len1 / n1) * (len2 / n2)


def _rounded_rect_samples(centre, e1, a: float, e2, b: float, r: float, h: float) -> tuple[np.ndarray, float]:
    """Cell centres (grid of about h) of the rounded rectangle centre + [-a, a] e1 + [-b, b] e2 with
    corner radius r (mm; 0: square), and the area of one cell (mm^2)."""
    pts, cell = _rect_samples(centre - a * e1 - b * e2, e1, 2 * a, e2, 2 * b, h)
    if r > 0:
        x, y = np.abs((pts - centre) @ e1) - (a - r), np.abs((pts - centre) @ e2) - (b - r)
        pts = pts[(x <= 0) | (y <= 0) | (x * x + y * y <= r * r)]
    return pts, cell


WALL_GRID = (8, 4)  # samples along and across a wall's planar strip when only its inside matters


def tooth_section(probe: ShapeProbe, p: PairInterface, t: Tooth, corner: float, clearance: float) -> float | None:
    """The narrowest planar contact (mm) tooth t of pair p makes on its side walls once built: of each wall
    with a sample inside the shape, the straight side between its footprint's corner rounds (the tooth keeps
    half extent - C/2 and corners of corner - C/2, so 2 (half extent - max(corner, C/2)) of plane; cnc3:
    w - 2R + C) and the depth both parts span (depth - C).  None when no wall lies inside the shape."""
    u = t.axis_u
    v = np.cross(p.normal, u)
    w = -p.normal if t.owner == p.i else p.normal
    flat = max(corner, 0.5 * clearance)
    o = t.center + 0.5 * clearance * w
    height = t.depth - clearance
    sections = []
    for half, other, e1, e2 in ((t.half_u, t.half_v, u, v), (t.half_v, t.half_u, v, u)):
        length = max(2 * (half - flat), 0.0)
        a = ((np.arange(WALL_GRID[0]) + 0.5) / WALL_GRID[0] - 0.5) * length
        b = (np.arange(WALL_GRID[1]) + 0.5) / WALL_GRID[1] * height
        strip = a[:, None, None] * e1 + b[None, :, None] * w
        for side in (-1.0, 1.0):
            if probe.contains((o + side * other * e2 + strip).reshape(-1, 3)).any():
                sections.append(min(length, height))
    return min(sections) if sections else None


def _tooth_faces(
    p: PairInterface, t: Tooth, h: float, corner: float, clearance: float
) -> tuple[list[tuple[np.ndarray, float]], tuple, tuple]:
    """Samples of the contact a tooth makes once built (core.realize.primitives.build_primitives): the
    planar parts of its 4 side walls, its cap, and its hole's mouth on Pi_ij, each as (points, cell area).

    With footprint corners of radius `corner` and clearance c, the tooth keeps (half extents - c/2,
    corner - c/2) and its hole gets (+ c/2, corner + c/2) about the same axes: their walls face each
    other, c apart, only along the straight sides (half extent - corner from the axis), and only over
    the depth both span (c/2 .. depth - c/2 from Pi_ij); the rounds are curved, which the contact
    classification leaves out.  The cap touches over the tooth's smaller rounded rectangle; the cone
    face loses the hole's larger one."""
    u = t.axis_u
    v = np.cross(p.normal, u)
    w = -p.normal if t.owner == p.i else p.normal  # the sweep, into the non-owner's cone
    hu, hv, d, r, c2 = t.half_u, t.half_v, t.depth, corner, 0.5 * clearance
    lu, lv, ld = 2 * (hu - r), 2 * (hv - r), d - clearance  # the straight sides, the shared depth
    o = t.center + c2 * w
    walls = [
        _rect_samples(o + sv * hv * v - (hu - r) * u, u, lu, w, ld, h)
        for sv in (-1, 1)  # v = -+half_v
    ] + [
        _rect_samples(o + su * hu * u - (hv - r) * v, v, lv, w, ld, h)
        for su in (-1, 1)  # u = -+half_u
    ]
    cap = _rounded_rect_samples(t.center + (d - c2) * w, u, hu - c2, v, hv - c2, max(r - c2, 0.0), h)
    mouth = _rounded_rect_samples(t.center, u, hu + c2, v, hv + c2, r + c2 if r > 0 else 0.0, h)
    return walls, cap, mouth


def _inside_area(probe: ShapeProbe, samples: tuple[np.ndarray, float]) -> float:
    pts, cell = samples
    return float(probe.contains(pts).sum()) * cell


def _cone_face(model: InterfaceModel, p: PairInterface, probe: ShapeProbe, h: float):
    """Cell centres of Pi_ij inside the shape and in both cones, and the cell area."""
    c = model.sphere.center
    u, v = _plane_basis(p.normal)
    lo, hi = probe.bbox
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - c
    a0, a1 = (corners @ u).min(), (corners @ u).max()
    b0, b1 = (corners @ v).min(), (corners @ v).max()
    pts, cell = _rect_samples(c + a0 * u + b0 * v, u, a1 - a0, v, b1 - b0, h)
    keep = np.all((pts >= lo) & (pts <= hi), axis=1)
    t = model.directions
    for k in range(len(t)):
        if k not in (p.i, p.j):
            keep &= (pts - c) @ (t[p.i] - t[k]) >= 0.0
    pts = pts[keep]
    return pts[probe.contains(pts)], cell


class HoldingPredictor:
    """Predicts candidates' holding on one shape; cone-face samples are kept per (centre, directions, pair).

    spacing: sample spacing (mm); default SPACING_FRACTION x the probe's bounding-box diagonal.
    tooth_corner, clearance: mm, the teeth as the realization builds them (_tooth_faces; cnc3: R - C/2, C);
    the caller checks them (core.kinematic_design.kinematic)."""

    def __init__(
        self, probe: ShapeProbe, spacing: float | None = None, tooth_corner: float = 0.0, clearance: float = 0.0
    ) -> None:
        self.probe = probe
        self.tooth_corner, self.clearance = float(tooth_corner), float(clearance)
        self.spacing = float(spacing) if spacing is not None else SPACING_FRACTION * float(probe.diagonal)
        if not self.spacing > 0:
            raise ValueError(f"spacing must be > 0 mm, got {self.spacing}")
        self._faces: dict[tuple, tuple[np.ndarray, float]] = {}

    def _face(self, model: InterfaceModel, p: PairInterface) -> tuple[np.ndarray, float]:
        key = (model.sphere.center.tobytes(), model.directions.tobytes(), p.i, p.j)
        if key not in self._faces:
            self._faces[key] = _cone_face(model, p, self.probe, self.spacing)
        return self._faces[key]

    def predict(self, model: InterfaceModel) -> PredictedHolding:
        """The predicted contact of every neighbouring pair of `model`."""
        h, out = self.spacing, []
        for p in model.pairs:
            face, cell = self._face(model, p)
            # a tooth's footprint lies on the cone face (its slab margin keeps it off the other planes):
            # where inside the shape its cap touches instead
            separating, sliding = float(len(face)) * cell, 0.0
            sections = []
            for t in p.teeth:
                walls, cap, mouth = _tooth_faces(p, t, h, self.tooth_corner, self.clearance)
                sliding += sum(_inside_area(self.probe, s) for s in walls)
                separating += _inside_area(self.probe, cap) - _inside_area(self.probe, mouth)
                # the built tooth's planar walls (the cnc3 rule wants >= 2R)
                sections.append(tooth_section(self.probe, p, t, self.tooth_corner, self.clearance))
            found = [x for x in sections if x is not None]
            out.append(PredictedInterface((p.i, p.j), sliding, separating, min(found) if found else None))
        return PredictedHolding(out, h)

    def key(self, model: InterfaceModel) -> tuple[float, float]:
        """Sort key of a kinematic candidate, lower is better: holding_key on its predicted holding (the
        larger predicted sliding share first, then the wider narrowest tooth)."""
        return holding_key(self.predict(model).as_section())


def predict_holding(
    model: InterfaceModel,
    probe: ShapeProbe,
    spacing: float | None = None,
    tooth_corner: float = 0.0,
    clearance: float = 0.0,
) -> PredictedHolding:
    """The predicted contact of every neighbouring pair of `model` on the shape `probe` describes, built
    with tooth footprint corners of radius `tooth_corner` and gap `clearance` (mm; see _tooth_faces)."""
    return HoldingPredictor(probe, spacing, tooth_corner, clearance).predict(model)
