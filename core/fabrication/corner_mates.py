"""Which concave corners along a tool axis an assembly has, and whether each has a rounded mate
(lengths in mm).  The evidence for the cnc3 dogbone rule (docs/design.md, "cnc3: the cuttability
rules"): a concave corner along a setup axis is either a round of radius >= R (the tool makes it)
whose mate on the neighbouring part carries the coaxial convex round of radius r - C (so the mate
fits), or a sharp corner, which only a dogbone could make.  Like core.fabrication.cnc3 it reads the
finished parts only and shares no code with the design stages.

A *corner round* of part i: a concave cylinder cut face whose axis is parallel to one of part i's
setups.  Its *mate*: a convex cylinder face of another part on the same axis line (within tol) with
radius r - C (within tol).  A round with no part within C + tol of its axis line faces empty
space or the input's own surface: nothing must fit it, so it needs no mate.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from core.fabrication.cnc3 import _unit_setups, check_part
from core.fabrication.part_geometry import COS_TOL, part_geometry


@dataclass
class CornerSurvey:
    """Per assembly: corner rounds with a rounded mate, without any neighbour (free), and with a
    neighbour that is not a coaxial round (unmated: such a corner would need a dogbone, or the
    mate a round); and the checker's sharp inside corners (each one a dogbone candidate)."""

    rounds: int = 0
    mated: int = 0
    free: int = 0
    unmated: list[dict] = field(default_factory=list)
    sharp: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def _line_distance(p: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> float:
    r = p - origin
    return float(np.linalg.norm(r - (r @ axis) * axis))


def survey_corners(parts, input_shape, setups_per_part, tool_radius: float, clearance: float) -> CornerSurvey:
    """Every concave cylinder cut face along a setup axis of every part, classed as mated, free or
    unmated (see module doc), plus the checker's sharp corners.  parts: build123d or OCP solids;
    setups_per_part: per part its [[x, y, z], ...] tool axes."""
    geos = [part_geometry(p, input_shape, tool_radius) for p in parts]
    tol = geos[0].tol if geos else 0.0
    out = CornerSurvey()
    for i, (geo, setups) in enumerate(zip(geos, setups_per_part)):
        units = _unit_setups(setups)
        res = check_part(parts[i], input_shape, setups, tool_radius, clearance)
        out.sharp += [{"part": i + 1, **c} for c in res.sharp_corners]
        for k, g in enumerate(geo.faces):
            if not (
                g.is_cut and g.surface == "cylinder" and g.concave and any(abs(g.axis @ d) >= COS_TOL for d in units)
            ):
                continue
            out.rounds += 1
            mate = None
            for j, other in enumerate(geos):
                if j == i:
                    continue
                mate = next(
                    (
                        m
                        for m, h in enumerate(other.faces)
                        if h.surface == "cylinder"
                        and not h.concave
                        and abs(h.axis @ g.axis) >= COS_TOL
                        and _line_distance(h.origin, g.origin, g.axis) <= 10 * tol
                        and abs(h.radius - (g.radius - clearance)) <= 10 * tol
                    ),
                    None,
                )
                if mate is not None:
                    break
            if mate is not None:
                out.mated += 1
                continue
            # no coaxial round: is any other part's material within C (+ tol) of the axis line?
            # (probed inside the round's own part-free region: the axis points at its samples' heights)
            p = g.samples.points
            heights = (p - g.origin) @ g.axis
            probes_on_axis = g.origin + heights[:, None] * g.axis
            touched = [
                j + 1
                for j, other in enumerate(geos)
                if j != i and any(other.is_inside(q, 0.1 * tol) for q in probes_on_axis)
            ]
            if touched:
                out.unmated.append(
                    {
                        "part": i + 1,
                        "face": k,
                        "radius": g.radius,
                        "axis": g.axis.tolist(),
                        "point": p[0].tolist(),
                        "neighbours": touched,
                    }
                )
            else:
                out.free += 1
    return out
