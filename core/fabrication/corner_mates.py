"""Which concave corners along a tool axis an assembly has, and whether each has a rounded mate
(lengths in mm).  The evidence for the cnc3 dogbone rule (docs/design.md, "cnc3: the cuttability
rules"): a concave corner along a setup axis is either a round of radius >= R (the tool makes it)
whose mate on the neighbouring part carries the coaxial convex round of radius r - C (so the mate
fits), or a sharp corner, which only a dogbone could make.  Like core.fabrication.cnc3 it reads the
finished parts only and shares no code with the design stages.

A *corner round* of part i: a concave cylinder cut face whose axis is parallel to one of part i's
setups.  Its *mate*: a convex cylinder face of another part on the same axis line (within tol) with
radius r - C (within tol).  A round with no part within C + tol of its axis line faces empty
space or the input's own surface: nothing must fit it, so it needs no mate.  A *dogbone*: a round with
no rounded mate where another part's straight edge parallel to the axis lies within r - C of the axis
line, along the round's own stretch of it: a square corner that fits the round with the clearance
(a dogbone's circle passes through the slot's corner, so the square mate's corner lies inside it).
Every other round with a neighbour is *unmated*: its neighbour's corner does not fit it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.GeomAbs import GeomAbs_Line
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS

from core.fabrication.cnc3 import _unit_setups, check_part
from core.fabrication.part_geometry import COS_TOL, as_shape, part_geometry


@dataclass
class CornerSurvey:
    """Per assembly: corner rounds with a rounded mate, without any neighbour (free), dogbones (a square
    mate that fits), and with a neighbour that fits neither way (unmated: a defect, the mate does not
    fit); and the checker's sharp inside corners (each one a dogbone candidate)."""

    rounds: int = 0
    mated: int = 0
    free: int = 0
    dogbones: list[dict] = field(default_factory=list)
    unmated: list[dict] = field(default_factory=list)
    sharp: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def _line_distance(p: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> float:
    r = p - origin
    return float(np.linalg.norm(r - (r @ axis) * axis))


def _lines(part) -> list[tuple[np.ndarray, np.ndarray]]:
    """The straight edges of a part as (start, end) points (mm)."""
    out = []
    exp = TopExp_Explorer(as_shape(part, "part").wrapped, TopAbs_EDGE)
    while exp.More():
        c = BRepAdaptor_Curve(TopoDS.Edge_s(exp.Current()))
        if c.GetType() == GeomAbs_Line:
            a, b = c.Value(c.FirstParameter()), c.Value(c.LastParameter())
            out.append((np.array([a.X(), a.Y(), a.Z()]), np.array([b.X(), b.Y(), b.Z()])))
        exp.Next()
    return out


def _square_mate(g, lines, clearance: float, tol: float) -> bool:
    """Does a straight edge (of another part) run along the round's axis within r - C of it, over the
    round's stretch of the axis?  Then its square corner fits the round (module doc: a dogbone)."""
    heights = (g.samples.points - g.origin) @ g.axis
    h0, h1 = float(heights.min()), float(heights.max())
    for a, b in lines:
        d = b - a
        length = float(np.linalg.norm(d))
        if length <= tol or abs(float(d @ g.axis)) < COS_TOL * length:
            continue
        if (
            max(_line_distance(a, g.origin, g.axis), _line_distance(b, g.origin, g.axis))
            > g.radius - clearance + 10 * tol
        ):
            continue
        s0, s1 = sorted(((a - g.origin) @ g.axis, (b - g.origin) @ g.axis))
        if s0 < h1 - tol and s1 > h0 + tol:
            return True
    return False


def survey_corners(parts, input_shape, setups_per_part, tool_radius: float, clearance: float) -> CornerSurvey:
    """Every concave cylinder cut face along a setup axis of every part, classed as mated, free, dogbone or
    unmated (see module doc), plus the checker's sharp corners.  parts: build123d or OCP solids;
    setups_per_part: per part its [[x, y, z], ...] tool axes."""
    geos = [part_geometry(p, input_shape, tool_radius) for p in parts]
    tol = geos[0].tol if geos else 0.0
    lines = [_lines(p) for p in parts]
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
            if not touched:
                out.free += 1
                continue
            rec = {"part": i + 1, "face": k, "radius": g.radius, "axis": g.axis.tolist(), "point": p[0].tolist()}
            square = [j for j in touched if _square_mate(g, lines[j - 1], clearance, tol)]
            if square:
                out.dogbones.append(rec | {"origin": g.origin.tolist(), "mates": square})
            else:
                out.unmated.append(rec | {"neighbours": touched})
    return out
