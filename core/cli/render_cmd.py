"""`coordasm render`: PNG pictures of a design (assembled, exploded, disassembly sequence, contacts, and
the stability pictures: contact forces, and the range of up directions that hold).

    coordasm render DESIGN_DIR_OR_STEP [--directions FILE] --out DIR [--frames N] [--json]

A design folder holds assembly.step (one solid per part, in part order) and design.json (with
"directions").  Directions come from --directions, else design.json, else the motion that
`verify` finds.  Contacts are found and classified on the B-rep by `core.verify`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from core.cli.jsonout import print_json
from core.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "render",
        help="write PNG pictures of a design (headless)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("design", help="a design folder (assembly.step + design.json) or a STEP/BREP file of parts")
    p.add_argument("--directions", help='JSON file {"directions": [[x, y, z], ...]}, one per part')
    p.add_argument("--out", required=True, help="folder for the PNG files")
    p.add_argument("--frames", type=int, default=4, help="frames of the disassembly sequence (default 4, >= 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object with the paths written")
    p.set_defaults(handler=run)


def _inputs(design: str) -> tuple[Path, Path | None]:
    p = Path(design)
    if p.is_dir():
        step = p / "assembly.step"
        if not step.is_file():
            raise InputError(
                f"{p} is a folder without assembly.step; give a design folder written by "
                "`coordasm design` or a STEP file"
            )
        meta = p / "design.json"
        return step, (meta if meta.is_file() else None)
    if not p.is_file():
        raise InputError(f"{p} does not exist; give a design folder or a STEP/BREP file")
    return p, None


def _design_directions(meta: Path | None):
    if meta is None:
        return None
    try:
        data = json.loads(meta.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{meta} is not valid JSON ({exc}); rewrite it with `coordasm design`") from None
    d = data.get("directions") if isinstance(data, dict) else None
    return None if d is None else np.asarray(d, dtype=float)


def _stability_pictures(solids, directions, meta: Path | None, out: str, title: str) -> list[str]:
    """contact_forces.png and tilt_range.png, under design.json's stability up and clearance (else +Z, 0)."""
    from core.physics.design_section import DEFAULT_UP, design_stability
    from core.render.stability_views import render_contact_forces, render_tilt_range

    data = json.loads(meta.read_text()) if meta is not None else {}
    up = (data.get("stability") or {}).get("up") or DEFAULT_UP
    friction = (data.get("stability") or {}).get("friction", 0.4)
    gap = float((data.get("inputs") or {}).get("clearance", 0.0))
    d = directions if directions is not None else np.zeros((0, 3))
    d = d if len(d) else None
    report, support = design_stability(solids, d, up, friction, gap)
    forces = render_contact_forces(solids, report, Path(out) / "contact_forces.png", title=f"{title}, {support}")
    if report.ground:  # on a frictionless floor any tilt slides the whole: show the joint's own range
        report, support = design_stability(solids, d, up, friction, gap, floor=False)
    return [forces, render_tilt_range(report, Path(out) / "tilt_range.png", title=f"{title}, {support}")]


def run(args) -> int:
    from core.verifier import verify
    from core.io.directions import read_directions
    from core.io.parts import load_parts
    from core.render.pictures import regions_for_render, render_design

    if args.frames < 2:
        raise InputError(f"--frames must be at least 2, got {args.frames}")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise InputError(f"--out {args.out} exists and is not a folder; give a folder for the PNG files")
    step, meta = _inputs(args.design)
    parts = load_parts([str(step)])
    solids = [p.solid for p in parts]
    for s, p in zip(solids, parts):
        s.label = p.label
    if args.directions:
        directions, source = read_directions(args.directions), args.directions
    else:
        directions, source = _design_directions(meta), str(meta) if meta else None
    if directions is not None and len(directions) != len(solids):
        raise InputError(f"{len(directions)} directions for {len(solids)} parts in {step}; give one per part")
    report = verify(solids, directions=directions)
    translations = directions
    if translations is None and report.motion is not None:
        translations, source = np.asarray(report.motion)[:, :3], "motion found by verify"
    regions = regions_for_render(report.extra.get("regions", []), solids)
    title = f"{step.parent.name if step.name == 'assembly.step' else step.stem}: {len(solids)} parts"
    pics = render_design(solids, translations, args.out, frames=args.frames, regions=regions, title=title)
    written = [pics[k] for k in ("assembled", "exploded", "sequence") if k in pics] + pics.get("frames", [])
    if "contacts" in pics:
        written.append(pics["contacts"])
    written += _stability_pictures(solids, directions, meta, args.out, title)
    summary = {
        "written": written,
        "directions_from": source,
        "unique_coordinate_motion": bool(report.unique_coordinate_motion),
        "reason": report.reason,
        "contact_counts": pics.get("contact_counts"),
        "contact_areas_mm2": pics.get("contact_areas"),
    }
    if args.json:
        print_json(summary)
    else:
        for path in written:
            print(f"wrote {path}")
        if translations is None:
            print("no motion to show (no directions, and verify found none): assembled view and contacts only")
        print(f"verdict: {'unique coordinate motion' if report.unique_coordinate_motion else 'no'} ({report.reason})")
    return 0
