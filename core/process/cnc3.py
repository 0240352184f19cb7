"""cnc3: the machining record of a realized design, its acceptance, and the CAM STEP files.

    mach = machine(real, shape, process)      # after core.realize.realize(..., tooth_corner=process.tooth_corner)
    mach.ok, mach.reason, mach.per_part       # per part: the design.json "machining" record

The construction makes the parts cuttable (core.process.options: tooth widths and spacing, rounded
footprints; core.process.setups: one setup per interface normal).  Here the realized parts are held to
it: the teeth actually built (after the realization's repairs) must keep the widths and spacing, each
part must need at most N setups, and the independent checker core.fabrication.cnc3.check_assembly
must pass on the final parts (clearance and rounds included).  A candidate that fails is rejected.
Lengths in mm, areas mm^2, volumes mm^3.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import build123d as bd
import numpy as np

from core.model.cones import cone_partition
from core.model.interface import InterfaceModel
from core.process.dogbone_line import dogbone_line
from core.process.options import Process
from core.process.setups import PartSetups, bed_area, cut_face_flags, in_setup_frame, part_setups

WIDTH_SLACK = 1e-6  # relative: a width computed as 2R + C in floating point is 2R + C
VOLUME_NOISE = 1e-9  # relative to the shape: a tiling difference below it is floating-point noise, shown as 0


@dataclass
class Machining:
    """ok: the design can be cut as recorded; reason: one line; per_part: design.json records;
    check: the independent checker's report (to_dict); volumes: tiling bookkeeping (mm^3)."""

    ok: bool
    reason: str
    per_part: list[dict[str, Any]] = field(default_factory=list)
    setups: list[PartSetups] = field(default_factory=list)
    check: dict[str, Any] | None = None
    volumes: dict[str, float] = field(default_factory=dict)
    stop: bool = False  # the failure holds for every candidate of these directions (setup count)

    def summary(self) -> dict[str, Any]:
        """The `--json` / human summary: per part its setups, tool, cut area per setup, dogbones, checker
        verdict and (once written) its STEP in the first setup's frame."""
        keys = ("part", "setups", "tool_radius", "cut_area_per_setup", "bed_area_per_setup", "dogbones", "check_ok")
        keys += ("step",)
        return {
            "ok": self.ok,
            "reason": self.reason,
            "volumes": self.volumes,
            "parts": [{k: m[k] for k in keys if k in m} for m in self.per_part],
        }


def tooth_problems(model: InterfaceModel, process: Process) -> list[str]:
    """Teeth (as built) narrower than the tool's bound 2R + C (2R of material after the clearance) or nearer
    than 2R to another tooth of their pair.  The design prefers 4R - C (side walls keep 2R of plane between
    the corner rounds) and goes below it only where that does not fit (docs/design.md section 6.1)."""
    from core.realize.teeth import footprint

    out = []
    w_min = process.min_tooth_width * (1 - WIDTH_SLACK)
    s_min = process.min_tooth_spacing * (1 - WIDTH_SLACK)
    for p in model.pairs:
        polys = [footprint(p, t) for t in p.teeth]
        for k, t in enumerate(p.teeth):
            w = 2 * min(t.half_u, t.half_v)
            if w < w_min:
                out.append(
                    f"tooth {k + 1} of pair {p.i + 1}-{p.j + 1} is {w:.4g} mm wide < 2R + C = "
                    f"{process.min_tooth_width:.4g} mm"
                )
            for m in range(k):
                gap = polys[k].distance(polys[m])
                if gap < s_min:
                    out.append(
                        f"teeth {m + 1} and {k + 1} of pair {p.i + 1}-{p.j + 1} are {gap:.4g} mm apart "
                        f"< 2R = {process.min_tooth_spacing:.4g} mm"
                    )
    return out


def machine(real, shape: bd.Solid, process: Process, shape_volume: float) -> Machining:
    """Setups, cut areas and the independent check of a realization's final parts (see module doc)."""
    from core.fabrication.cnc3 import check_assembly

    problems = tooth_problems(real.model, process)
    if problems:
        return Machining(
            False, f"cnc3: {problems[0]}" + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else "")
        )
    partition = cone_partition(real.model.directions, real.model.sphere.center)
    tol = 1e-5 * float(shape.bounding_box().diagonal)
    setups = [part_setups(p, cut_face_flags(p, shape, tol), partition, i) for i, p in enumerate(real.parts)]
    counts = [len(s.setups) for s in setups]
    worst = int(np.argmax(counts))
    if counts[worst] > process.max_setups:
        return Machining(
            False,
            f"cnc3: part {worst + 1} has {counts[worst]} distinct interface normals, so it needs "
            f"{counts[worst]} setups > --max-setups {process.max_setups}; raise --max-setups or "
            "choose directions that give each part fewer neighbours",
            setups=setups,
            stop=True,
        )
    report = check_assembly(
        list(real.parts),
        shape,
        [[d.tolist() for d in s.setups] for s in setups],
        process.tool_radius,
        clearance=process.clearance,
    )
    volumes = machining_volumes(shape_volume, real.nominal_parts, real.parts)
    per_part = []
    for i, (p, s, pc) in enumerate(zip(real.parts, setups, report.parts)):
        per_part.append(
            {
                "part": i + 1,
                "setups": [d.tolist() for d in s.setups],
                "tool_radius": process.tool_radius,
                "max_setups": process.max_setups,
                "clearance": process.clearance,
                "cut_area_per_setup": [float(a) for a in s.cut_area_per_setup],
                "bed_area_per_setup": [bed_area(p, d) for d in s.setups],
                "cut_area": s.cut_area,
                "cut_area_no_setup": s.unassigned_area,
                "setup_neighbours": [k + 1 for k in s.neighbours],
                "tooth_corner_radius": process.tool_radius - process.clearance,
                "pocket_corner_radius": process.tool_radius,
                # every concave corner along a tool axis is a tooth pocket, rounded by construction; a
                # corner the checker still finds sharp rejects the candidate instead of getting a dogbone
                "dogbones": [],
                "check_ok": bool(pc.ok),
                "check": pc.to_dict(),
            }
        )
    return checked_machining(report, per_part, setups, max(counts), process, volumes)


def machining_volumes(shape_volume: float, nominal_parts, parts, dogbones: float = 0.0) -> dict[str, float]:
    """The machining record's volumes (mm^3): the shape, the nominal and the final parts.  Rounds are exact
    mates (a tooth's or tenon's convex round fills its pocket's concave one at C = 0), so they remove
    nothing from the nominal tiling; what the final parts lack is the clearance gaps and, where the nominal
    parts have none (the board joint's), the dogbones (dogbones: their volume, measured by the caller)."""
    nominal_vol = float(sum(p.volume for p in nominal_parts))
    final_vol = float(sum(p.volume for p in parts))
    return {
        "shape": shape_volume,
        "nominal_parts": nominal_vol,
        "final_parts": final_vol,
        "removed_by_rounds_and_dogbones": shape_volume - nominal_vol + dogbones,
        "clearance_gaps": nominal_vol - final_vol - dogbones,
    }


def checked_machining(
    report, per_part: list[dict[str, Any]], setups: list, most_setups: int, process: Process, volumes: dict[str, float]
) -> Machining:
    """The Machining of final parts judged by the independent checker's report (one verdict line)."""
    check = report.to_dict()
    if not report.ok:
        bad = [m["part"] for m in per_part if not m["check_ok"]]
        first = next((pc for pc in report.parts if not pc.ok), None)
        why = "; ".join(str(x) for x in (first.problems[:2] if first is not None else []))
        return Machining(False, f"cnc3 check failed on part(s) {bad}: {why}", per_part, setups, check, volumes)
    return Machining(
        True,
        f"cnc3: every part cuttable with a {process.tool_radius:g} mm radius flat end mill in "
        f"at most {most_setups} setups (checked on the final parts)",
        per_part,
        setups,
        check,
        volumes,
    )


def format_machining(mach: Machining) -> list[str]:
    """The human CLI summary: one line for the verdict, one per part (setups, cut area per setup)."""
    lines = [mach.reason]
    for m in mach.per_part:
        setups = ", ".join(
            f"[{d[0]:.3f}, {d[1]:.3f}, {d[2]:.3f}] {a:.0f} mm^2" for d, a in zip(m["setups"], m["cut_area_per_setup"])
        )
        lines.append(
            f"  part {m['part']}: {len(m['setups'])} setup(s): {setups}"
            + _fixture_note(m.get("bed_area_per_setup", []))
        )
        if m["dogbones"]:
            lines.append(f"    {dogbone_line(m['part'], m['dogbones'])}")
    v = mach.volumes
    if v:
        removed = v["removed_by_rounds_and_dogbones"]
        removed = 0.0 if abs(removed) <= VOLUME_NOISE * v["shape"] else removed  # no "-4.66e-10 mm^3"
        lines.append(
            f"  volume removed by rounds and dogbones {removed:.3g} mm^3, clearance gaps {v['clearance_gaps']:.4g} mm^3"
        )
    return lines


def _fixture_note(bed_areas: list[float]) -> str:
    """The summary line's note on the setups in which no flat face of the part lies on the bed."""
    tilted = [k + 1 for k, a in enumerate(bed_areas) if a <= 0.0]
    if not tilted:
        return ""
    if len(tilted) == 1:
        return f"; setup {tilted[0]} needs a fixture (no flat face on the bed)"
    return f"; setups {', '.join(str(k) for k in tilted)} need a fixture (no flat face on the bed)"


def write_cnc_steps(parts: list[bd.Shape], per_part: list[dict[str, Any]], folder: Path) -> list[str]:
    """One STEP per part in its first setup's frame (tool axis +Z, stock face on z = 0) into folder;
    each record gets "step" (relative name) and "frame" (to map CAM coordinates back)."""
    from core.io.export import _safe_name, write_step

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for p, rec in zip(parts, per_part):
        moved, frame = in_setup_frame(p, np.asarray(rec["setups"][0], float))
        path = write_step([moved], folder / f"{_safe_name(p.label)}.step", label=p.label)
        rec["step"] = f"{folder.name}/{path.name}"
        rec["frame"] = frame
        out.append(str(path))
    return out
