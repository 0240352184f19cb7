"""How a kinematic candidate will hold by its faces, predicted from its interface model alone (issue #10
item 7, "rank candidates by them"): no B-rep, only the cone planes, the tooth prisms and the shape probe.
Lengths mm, areas mm^2.

Per neighbouring pair (i, j) the realized parts touch on (docs/design.md section 15):

* the cone face: the points of Pi_ij inside the shape that lie in both closed cones F_i and F_j
  (on Pi_ij, x is in F_j exactly when it is in F_i), minus the tooth footprints: separating;
* each tooth's cap (its rectangle moved by depth along the sweep), where inside the shape: separating;
* each tooth's four side walls, where inside the shape: sliding (they contain n_ij, the relative motion).

All are sampled on square grids of spacing SPACING_FRACTION x the probe's bounding-box diagonal (cell
centres, probe.contains); a HoldingPredictor keeps each cone face's samples, which every candidate of one
partition shares, so a further candidate costs only its teeth's samples.  The prediction ignores what the
realization adds afterwards (clearance, tooth rounds, thin repairs, fillets); tests/test_holding_predict.py
and bench/bench_sliding.py measure how far that moves the share on the final B-rep.

The predicted section is the narrowest tooth extent (width along either rectangle side, or depth): the
size the cnc3 rule holds to >= 2R.  `as_section()` has the keys of core.fabrication.holding.holding_section
that its `holding_key` reads, so predicted and measured designs rank by the same rule.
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


def _tooth_faces(p: PairInterface, t: Tooth, h: float) -> tuple[list[tuple[np.ndarray, float]], tuple, tuple]:
    """Samples of a tooth's 4 side walls, its cap and its footprint on Pi_ij, each as (points, cell area)."""
    v0, v1, _v2, v3, c0 = p.tooth_vertices(t)[:5]
    au, av = t.axis_u, np.cross(p.normal, t.axis_u)
    sweep = c0 - v0
    w, d = 2 * t.half_u, t.depth
    hv = 2 * t.half_v
    e = sweep / d
    walls = [
        _rect_samples(v0, au, w, e, d, h),  # v = -half_v
        _rect_samples(v3, au, w, e, d, h),  # v = +half_v
        _rect_samples(v0, av, hv, e, d, h),  # u = -half_u
        _rect_samples(v1, av, hv, e, d, h),  # u = +half_u
    ]
    return walls, _rect_samples(c0, au, w, av, hv, h), _rect_samples(v0, au, w, av, hv, h)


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

    spacing: sample spacing (mm); default SPACING_FRACTION x the probe's bounding-box diagonal."""

    def __init__(self, probe: ShapeProbe, spacing: float | None = None) -> None:
        self.probe = probe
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
                walls, cap, foot = _tooth_faces(p, t, h)
                sliding += sum(_inside_area(self.probe, s) for s in walls)
                separating += _inside_area(self.probe, cap) - _inside_area(self.probe, foot)
                sections.append(min(2 * t.half_u, 2 * t.half_v, t.depth))
            out.append(PredictedInterface((p.i, p.j), sliding, separating, min(sections) if sections else None))
        return PredictedHolding(out, h)

    def key(self, model: InterfaceModel) -> tuple[float, float]:
        """Sort key of a kinematic candidate, lower is better: holding_key on its predicted holding (the
        larger predicted sliding share first, then the wider narrowest tooth)."""
        return holding_key(self.predict(model).as_section())


def predict_holding(model: InterfaceModel, probe: ShapeProbe, spacing: float | None = None) -> PredictedHolding:
    """The predicted contact of every neighbouring pair of `model` on the shape `probe` describes."""
    return HoldingPredictor(probe, spacing).predict(model)
