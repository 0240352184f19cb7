"""Checks and repairs of the teeth of an InterfaceModel before any geometry is built.

A tooth owned by o on the pair (o, q) is a convex prism reaching into F_q.  It is sound when
* it lies in the half-slab of Pi_oq inside F_q (else it pokes into a third part: docs/design.md
  section 4.2, "The medial slab": measured 8-9 % lost volume and blocking faces without this), with a margin m:
  every vertex is >= m from the other cone planes of F_q and >= m nearer Pi_oq than them;
  convexity makes the vertex test exact;
* it is not thin: both widths and the depth >= tau (plus the clearance, which it loses);
* its footprint keeps >= tau + clearance from every other tooth of the same pair (the wall
  between two holes, and room for both gaps).
`fit_tooth` shrinks a tooth (depth, then width, then the inner end of the ridge) until it is
sound; `repair_teeth` applies the geometric part of that to a whole model, logs each change and
lists the thin walls.  Lengths in mm.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon

from core.model.cones import ConePartition
from core.model.interface import InterfaceModel, PairInterface, Tooth


def slab_violation(part: ConePartition, pair: PairInterface, tooth: Tooth, margin: float, grow: float = 0.0) -> float:
    """How far (mm) the tooth's worst vertex misses the margin-tightened half-slab (<= 0: inside).

    grow (mm) enlarges the prism's sides and cap first (the hole a clearance cuts).
    """
    other = pair.j if tooth.owner == pair.i else pair.i
    t = (
        tooth
        if grow == 0
        else Tooth(
            tooth.center, tooth.axis_u, tooth.half_u + grow, tooth.half_v + grow, tooth.depth + grow, tooth.owner
        )
    )
    pts = pair.tooth_vertices(t)
    dist = part.plane_distances(other, pts)
    d_own = dist[tooth.owner]
    worst = float(np.max(-d_own))  # the prism must stay on the non-owner's side of Pi
    for k, dk in dist.items():
        if k == tooth.owner:
            continue
        worst = max(worst, float(np.max(margin - dk)), float(np.max(d_own - (dk - margin))))
    return worst


def fit_tooth(
    part: ConePartition, pair: PairInterface, tooth: Tooth, margin: float, min_size: float = 0.0, grow: float = 0.0
) -> Tooth | None:
    """The largest shrink of `tooth` that is sound (see module doc), or None if none is."""

    def ok(t: Tooth) -> bool:
        # 2 % slack on the margin: a wall 0.98 tau thick is no fabrication defect, and models made
        # with a slightly different diagonal (mesh probe vs B-rep) should not be shrunk for it
        return slab_violation(part, pair, t, 0.98 * margin, grow) <= 1e-9 * max(1.0, margin)

    if ok(tooth):
        return tooth
    lo_size = max(min_size, 1e-9)
    t = copy.deepcopy(tooth)
    # 1. depth: bisection on [min_size, depth]
    base = copy.deepcopy(t)
    base.depth = lo_size
    if ok(base):
        a, b = lo_size, t.depth
        for _ in range(40):
            mid = 0.5 * (a + b)
            base.depth = mid
            a, b = (mid, b) if ok(base) else (a, mid)
        base.depth = a
        return base
    # 2. width along v, at the minimal depth
    for hv in np.linspace(t.half_v, max(lo_size / 2, 1e-9), 12):
        base.half_v = hv
        if ok(base):
            return fit_tooth(part, pair, base, margin, min_size, grow) if base.depth < t.depth else base
    # 3. move the inner end (nearer C) outward: keep the far end fixed
    base.half_v = t.half_v
    c = part.center
    sign = 1.0 if (t.center - c) @ t.axis_u >= 0 else -1.0
    far = t.center + sign * t.half_u * t.axis_u
    for frac in np.linspace(0.9, 0.5, 5):
        hu = frac * t.half_u
        if 2 * hu < lo_size:
            break
        cand = Tooth(far - sign * hu * t.axis_u, t.axis_u, hu, t.half_v, t.depth, t.owner)
        if ok(cand):
            return cand
        cand.depth = lo_size
        if ok(cand):
            return fit_tooth(
                part, pair, Tooth(cand.center, cand.axis_u, hu, t.half_v, t.depth, t.owner), margin, min_size, grow
            )
    return None


def footprint(pair: PairInterface, tooth: Tooth) -> Polygon:
    """The tooth's base rectangle in 2-D coordinates of Pi_ij."""
    n = pair.normal
    a = np.eye(3)[np.argmin(np.abs(n))]
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    base = pair.tooth_vertices(tooth)[:4]
    return Polygon([(p @ e1, p @ e2) for p in base])


@dataclass
class TeethReport:
    """What the tooth checks found and changed (JSON-able via to_dict)."""

    checked: int = 0
    shrunk: list[dict] = field(default_factory=list)
    dropped: list[dict] = field(default_factory=list)
    thin: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"checked": self.checked, "shrunk": self.shrunk, "dropped": self.dropped, "thin": self.thin}


def thin_reasons(part: ConePartition, pair: PairInterface, tooth: Tooth, tau: float) -> list[str]:
    """Why a (slab-sound) tooth makes walls thinner than tau (mm), if it does."""
    out = []
    tau = 0.98 * tau  # the same 2 % slack as the slab margin
    if 2 * tooth.half_u < tau or 2 * tooth.half_v < tau:
        out.append(f"width {2 * min(tooth.half_u, tooth.half_v):.4g} mm < {tau:.4g} mm")
    if tooth.depth < tau:
        out.append(f"depth {tooth.depth:.4g} mm < {tau:.4g} mm")
    v = slab_violation(part, pair, tooth, tau)
    if v > 0.02 * tau:
        out.append(f"wall to a third part {tau - v:.4g} mm < {tau:.4g} mm")
    return out


def repair_teeth(
    model: InterfaceModel, part: ConePartition, tau: float, clearance: float, slab_margin: float
) -> tuple[InterfaceModel, TeethReport]:
    """A copy of `model` whose teeth can all be built; every shrink, drop and thin wall is logged.

    Repairs are limited to what geometry needs: a tooth that leaves its half-slab (kept
    `slab_margin` mm inside, which must exceed clearance / 2 for the gaps) is shrunk, or dropped
    if it cannot be; a tooth no wider than the clearance, or overlapping another tooth of its
    pair, is dropped.  Walls thinner than tau (mm) are reported in `thin` (the caller decides:
    dropping a tooth of a valid design usually breaks its locking).
    """
    rep = TeethReport()
    new_pairs = []
    h = clearance / 2
    for pair in model.pairs:
        kept: list[Tooth] = []
        for k, tooth in enumerate(pair.teeth):
            rep.checked += 1
            where = {"pair": [pair.i + 1, pair.j + 1], "tooth": k, "owner": tooth.owner + 1}
            if tooth.owner not in (pair.i, pair.j):
                rep.dropped.append({**where, "reason": "owner is not one of the pair's parts"})
                continue
            if min(2 * tooth.half_u, 2 * tooth.half_v, tooth.depth) <= 2 * clearance:
                rep.dropped.append({**where, "reason": f"not wider than twice the clearance {clearance:.4g} mm"})
                continue
            fitted = fit_tooth(part, pair, tooth, slab_margin, min_size=2 * clearance + 1e-9, grow=h)
            if fitted is None:
                rep.dropped.append({**where, "reason": "cannot be shrunk into its half-slab"})
                continue
            if fitted is not tooth:
                rep.shrunk.append(
                    {
                        **where,
                        "reason": "left its half-slab (with the clearance margin)",
                        "before": [tooth.half_u, tooth.half_v, tooth.depth],
                        "after": [fitted.half_u, fitted.half_v, fitted.depth],
                    }
                )
            poly = footprint(pair, fitted)
            dists = [footprint(pair, t).distance(poly) for t in kept]
            if any(d <= clearance for d in dists):
                rep.dropped.append(
                    {**where, "reason": "overlaps another tooth of its pair (or is within the clearance)"}
                )
                continue
            why = thin_reasons(part, pair, fitted, tau)
            close = [m for m, d in enumerate(dists) if d < tau]
            if close:
                why.append(f"{min(dists):.4g} mm from tooth {close[0]} of the pair < {tau:.4g} mm")
            if why:
                rep.thin.append({**where, "reasons": why})
            kept.append(fitted)
        new_pairs.append(PairInterface(pair.i, pair.j, pair.normal, kept))
    return InterfaceModel(model.directions.copy(), copy.deepcopy(model.sphere), new_pairs, list(model.steps)), rep
