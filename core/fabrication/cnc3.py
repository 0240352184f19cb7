"""Can a 3-axis router cut this part?  The independent cuttability check of the `cnc3` process.

Each part is cut alone with a flat end mill of radius R (mm), fixed in a few setups; a setup is a
unit tool-axis direction d in the model frame, the tool coming from +d.  The check judges only the
B-rep part, the input shape (to tell cut faces from the input's own surface) and the setups; it
shares no code with the design stages.  Rules and tolerances: docs/design.md, "cnc3: the
cuttability rules".  Face and setup indices are 0-based (faces() order, setup list order).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from core.errors import InputError
from core.fabrication.cnc3_features import sharp_corners, slots_and_teeth
from core.fabrication.part_geometry import COS_TOL, SIN_TOL, PartGeometry, part_geometry
from core.jsonable import strict

EXACT_COVER_LIMIT = 20000  # propose_setups tries every combination of fewer setups up to this many


@dataclass
class FaceCut:
    """How one face of a part is cut.

    kind:  "input" (on the input's own surface: not machined, never counted), "floor", "wall",
           "round", or "uncuttable" (no setup gives it a class);
    setup: the first setup where it is cuttable, else the first where it has a class (then
           reachable is False), None for input and uncuttable faces;
    area:  mm^2 machined (an input face: its whole area; a face partly on the input's surface: its cut part,
           the only part the rules judge, docs/design.md section 6); note: why it is not cuttable, if it is not.
    """

    index: int
    kind: str
    setup: int | None
    area: float
    reachable: bool
    note: str = ""


@dataclass
class PartCuttability:
    """The verdict for one part (areas mm^2, lengths mm).  ok: every cut face is cuttable and no
    corner, slot, tooth or round breaks a rule."""

    ok: bool
    setups: list[list[float]]
    tool_radius: float
    clearance: float
    cut_area: float
    cut_area_per_setup: list[float]
    uncuttable_area: float
    unreachable_area: float
    sharp_corners: list[dict] = field(default_factory=list)
    narrow_slots: list[dict] = field(default_factory=list)
    thin_teeth: list[dict] = field(default_factory=list)
    small_rounds: list[dict] = field(default_factory=list)
    faces: list[FaceCut] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return strict(asdict(self))


@dataclass
class Cnc3Report:
    """The verdict for an assembly: one PartCuttability per part, in part order."""

    ok: bool
    parts: list[PartCuttability]

    def to_dict(self) -> dict:
        return {"ok": self.ok, "parts": [p.to_dict() for p in self.parts]}


def _unit_setups(setups) -> list[np.ndarray]:
    try:
        arr = np.asarray(setups, dtype=float)
    except (TypeError, ValueError):
        raise InputError("setups must be a list of [x, y, z] tool-axis directions") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or len(arr) == 0:
        raise InputError("setups must be a non-empty list of [x, y, z] tool-axis directions")
    norm = np.linalg.norm(arr, axis=1)
    if not np.all(np.isfinite(arr)) or np.any(norm < 1e-12):
        raise InputError("every setup must be a finite, non-zero [x, y, z] tool-axis direction")
    return list(arr / norm[:, None])


def _check_lengths(tool_radius: float, clearance: float) -> None:
    if not (isinstance(tool_radius, (int, float)) and math.isfinite(tool_radius) and tool_radius > 0):
        raise InputError(f"tool radius must be a number of millimetres > 0, got {tool_radius}")
    if not (isinstance(clearance, (int, float)) and math.isfinite(clearance) and clearance >= 0):
        raise InputError(f"clearance must be a number of millimetres >= 0, got {clearance}")


def _fmt(v) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"


def _judge_faces(geo: PartGeometry, setups: list[np.ndarray]) -> list[FaceCut]:
    out = []
    for i, g in enumerate(geo.faces):
        if not g.is_cut:
            out.append(FaceCut(i, "input", None, g.area, True, "on the input's surface"))
            continue
        out.append(_judge_cut_face(geo, i, setups))
    return out


def _judge_cut_face(geo: PartGeometry, i: int, setups: list[np.ndarray]) -> FaceCut:
    """A cut face's class and setup; a face partly on the input's surface says how much of it is stock."""
    g = geo.faces[i]
    stock = f"; {g.area - g.cut_area:.1f} of its {g.area:.1f} mm^2 on the input's surface" if g.is_partly_cut else ""
    classes = [geo.face_class(i, d) for d in setups]
    first_class = next((s for s, c in enumerate(classes) if c.kind is not None), None)
    if first_class is None:
        # the most telling reason: a too-tight concave round over "not perpendicular to the axis"
        note = next((c.note for c in classes if "concave" in c.note), classes[0].note)
        return FaceCut(i, "uncuttable", None, g.cut_area, False, note + stock)
    good = next((s for s, c in enumerate(classes) if c.kind is not None and geo.blocked_at(i, setups[s]) is None), None)
    if good is not None:
        return FaceCut(i, classes[good].kind, good, g.cut_area, True, stock.removeprefix("; "))
    p = geo.blocked_at(i, setups[first_class])
    note = f"the tool from {_fmt(setups[first_class])} is blocked above {_fmt(p)}"
    return FaceCut(i, classes[first_class].kind, first_class, g.cut_area, False, note + stock)


def _small_rounds(geo: PartGeometry, setups: list[np.ndarray]) -> list[dict]:
    """Curved cut faces that would be walls or rounds of some setup but bend concavely tighter than
    the tool radius (a cylinder of radius < R along the axis, or any curved wall)."""
    out = []
    for i, g in enumerate(geo.faces):
        if not (g.is_cut and g.surface != "plane" and g.concave_radius < geo.tool_radius - geo.tol):
            continue
        n = g.samples.normals
        s = next(
            (
                s
                for s, d in enumerate(setups)
                if (abs(g.axis @ d) >= COS_TOL if g.surface == "cylinder" else np.all(np.abs(n @ d) <= SIN_TOL))
            ),
            None,
        )
        if s is not None:
            out.append({"face": i, "radius": g.concave_radius, "setup": s, "point": g.samples.points[0].tolist()})
    return out


def _problems(faces: list[FaceCut], res: PartCuttability, setups: list[np.ndarray]) -> list[str]:
    R, C = res.tool_radius, res.clearance
    lines = []
    for f in faces:
        if f.kind == "uncuttable":
            lines.append(f"face {f.index} ({f.area:.4g} mm^2) is cut in no setup: {f.note}")
        elif not f.reachable:
            lines.append(f"face {f.index} ({f.area:.4g} mm^2), a {f.kind} of setup {_fmt(setups[f.setup])}: {f.note}")
    for c in res.sharp_corners:
        lines.append(
            f"sharp inside corner from {_fmt(c['p0'])} to {_fmt(c['p1'])} (faces {c['faces'][0]} and "
            f"{c['faces'][1]}) along setup {_fmt(setups[c['setup']])}: make it a round of radius >= {R:.4g} mm"
        )
    for s in res.narrow_slots:
        lines.append(
            f"slot between faces {s['faces'][0]} and {s['faces'][1]} is {s['width']:.4g} mm wide near "
            f"{_fmt(s['point'])}; a tool of radius {R:.4g} mm with clearance {C:.4g} mm needs "
            f">= {2 * R + C:.4g} mm"
        )
    for t in res.thin_teeth:
        lines.append(
            f"tooth between faces {t['faces'][0]} and {t['faces'][1]} is {t['width']:.4g} mm thick near "
            f"{_fmt(t['point'])}; it must be >= 2R = {2 * R:.4g} mm"
        )
    return lines


def check_part(
    part, input_shape, setups, tool_radius: float, clearance: float = 0.0, *, tol: float | None = None
) -> PartCuttability:
    """Judge one part: every cut face cuttable in one of `setups` (floor, wall or round, and
    reachable from +d), no sharp inside corner along a setup axis, no slot narrower than
    2 tool_radius + clearance, no tooth thinner than 2 tool_radius, no concave round below
    tool_radius.  part, input_shape: build123d or OCP shapes; setups: [[x, y, z], ...] tool axes
    (normalised here); tool_radius, clearance in mm; tol (mm): on-surface distance, default 1e-6 of
    the input's bbox diagonal."""
    _check_lengths(tool_radius, clearance)
    units = _unit_setups(setups)
    geo = part_geometry(part, input_shape, tool_radius, tol)
    faces = _judge_faces(geo, units)
    per_setup = [0.0] * len(units)
    for f in faces:
        if f.kind != "input" and f.reachable and f.kind != "uncuttable":
            per_setup[f.setup] += f.area
    slots, teeth = slots_and_teeth(geo, units, clearance)
    res = PartCuttability(
        ok=False,
        setups=[u.tolist() for u in units],
        tool_radius=float(tool_radius),
        clearance=float(clearance),
        cut_area=sum(f.area for f in faces if f.kind != "input"),
        cut_area_per_setup=per_setup,
        uncuttable_area=sum(f.area for f in faces if f.kind == "uncuttable"),
        unreachable_area=sum(f.area for f in faces if f.kind not in ("input", "uncuttable") and not f.reachable),
        sharp_corners=sharp_corners(geo, units),
        narrow_slots=slots,
        thin_teeth=teeth,
        small_rounds=_small_rounds(geo, units),
        faces=faces,
    )
    res.problems = _problems(faces, res, units)
    res.ok = not res.problems
    return res


def check_assembly(parts, input_shape, setups_per_part, tool_radius: float, clearance: float = 0.0) -> Cnc3Report:
    """check_part for every part, with its own setups (setups_per_part[i] for parts[i])."""
    if len(setups_per_part) != len(parts):
        raise InputError(f"{len(setups_per_part)} setup lists given for {len(parts)} parts; give one list per part")
    out = [check_part(p, input_shape, s, tool_radius, clearance) for p, s in zip(parts, setups_per_part)]
    for k, r in enumerate(out):
        r.problems = [f"part {k + 1}: {line}" for line in r.problems]
    return Cnc3Report(all(r.ok for r in out), out)


def _candidates(geo: PartGeometry) -> list[np.ndarray]:
    """Tool axes worth trying: outward normals of planar cut faces, cut cylinders' axes both ways
    (largest faces first, repeats dropped)."""
    raw = []
    for g in sorted((g for g in geo.faces if g.is_cut), key=lambda g: -g.cut_area):
        if g.surface == "plane" and g.normal is not None:
            raw.append(g.normal)
        elif g.surface == "cylinder":
            raw.extend([g.axis, -g.axis])
    out: list[np.ndarray] = []
    for d in raw:
        if all(d @ e < COS_TOL for e in out):
            out.append(d / np.linalg.norm(d))
    return out


def propose_setups(part, input_shape, tool_radius: float, max_setups: int = 3) -> list[np.ndarray]:
    """The fewest setups (at most max_setups) among the candidate axes that make every cut face
    cuttable; where no such set exists, the max_setups that cover the most cut area.  Greedy set
    cover, then an exhaustive search for a smaller cover where the combinations are few."""
    _check_lengths(tool_radius, 0.0)
    if not (isinstance(max_setups, int) and max_setups >= 1):
        raise InputError(f"max setups must be an integer >= 1, got {max_setups}")
    geo = part_geometry(part, input_shape, tool_radius)
    cut = [i for i, g in enumerate(geo.faces) if g.is_cut]
    cands = _candidates(geo)
    if not cut or not cands:
        return []
    covers = [frozenset(i for i in cut if geo.cuttable(i, d)) for d in cands]
    area = {i: geo.faces[i].cut_area for i in cut}
    coverable = frozenset().union(*covers)
    chosen: list[int] = []
    done: frozenset = frozenset()
    while done != coverable and len(chosen) < max_setups:
        k = max(range(len(cands)), key=lambda c: (sum(area[i] for i in covers[c] - done), -c))
        chosen.append(k)
        done |= covers[k]
    for n in range(1, len(chosen)):
        if math.comb(len(cands), n) > EXACT_COVER_LIMIT:
            break
        best = next(
            (
                c
                for c in itertools.combinations(range(len(cands)), n)
                if frozenset().union(*(covers[k] for k in c)) >= done
            ),
            None,
        )
        if best is not None:
            chosen = list(best)
            break
    return [cands[k] for k in chosen]
