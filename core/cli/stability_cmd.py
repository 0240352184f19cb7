"""`coordasm stability PARTS.step [MORE ...] [--directions FILE] [--up X,Y,Z] [--held I,J | --ground]
[--friction MU] [--density RHO] [--gap MM] [--json]`.

Exit 0: the assembly holds at --friction; 1: it does not; 2: bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from core.errors import InputError


def parse_vector(text: str, what: str) -> list[float]:
    """'X,Y,Z' -> three finite floats; InputError naming the option otherwise."""
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        v = []
    if len(v) != 3 or not all(abs(x) < float("inf") for x in v):
        raise InputError(f"{what} must be three numbers X,Y,Z (e.g. 0,0,1), got {text!r}")
    return v


def parse_held(text: str) -> list[int]:
    """'I,J' (1-based part numbers) -> 0-based indices."""
    try:
        vals = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        vals = []
    if not vals or any(v < 1 for v in vals):
        raise InputError(f"--held must be part numbers I,J counted from 1, got {text!r}")
    return [v - 1 for v in vals]


def register(sub: argparse._SubParsersAction) -> None:
    from core.cli.design_cmd import _one_line_errors

    p = sub.add_parser(
        "stability",
        help="does an assembly hold under its own weight, with how much friction, and how loose is it",
        description="Gravity along -up on parts of uniform density: equilibrium of the contact forces (compressive, "
        "Coulomb friction), the least friction coefficient mu* that holds it, the energy slope of the "
        "disassembly motion, how far up may tilt, and the play of every part within the gaps. Exit 0 "
        "holds at --friction, 1 does not hold, 2 bad input. Write negative vectors as --up=-1,0,0.",
    )
    p.add_argument(
        "parts", nargs="+", metavar="PARTS", help="STEP file with several solids, or several STEP/BREP files"
    )
    p.add_argument(
        "--directions",
        metavar="FILE",
        help='JSON {"directions": [[x, y, z], ...]}, one per part; a zero direction holds that part',
    )
    p.add_argument("--up", default="0,0,1", metavar="X,Y,Z", help="the upward direction (default 0,0,1)")
    support = p.add_mutually_exclusive_group()
    support.add_argument("--held", metavar="I,J", help="parts held still, numbered from 1")
    support.add_argument(
        "--ground",
        action="store_true",
        help="rest the assembly on a floor under its lowest points (the default when nothing is held)",
    )
    p.add_argument(
        "--friction",
        type=float,
        default=0.4,
        metavar="MU",
        help="Coulomb friction coefficient for the verdict (default 0.4, about wood on wood)",
    )
    p.add_argument(
        "--density",
        type=float,
        default=1.0,
        metavar="RHO",
        help="mass per mm^3 (default 1: forces in weights of 1 mm^3)",
    )
    p.add_argument(
        "--gap",
        type=float,
        default=0.0,
        metavar="MM",
        help="faces up to this far apart are contacts with that clearance (as verify); sets the play",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    _one_line_errors(p, "stability")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from core.io.part_files import check_part_file

    for name in args.parts:  # before the kernel import
        check_part_file(Path(name))
    from core.io.directions import read_directions
    from core.physics.stability import stability

    up = parse_vector(args.up, "--up")
    held = parse_held(args.held) if args.held else None
    directions = read_directions(args.directions) if args.directions else None
    report = stability(
        args.parts,
        directions=directions,
        up=up,
        held=held,
        ground=True if args.ground else None,
        friction=args.friction,
        density=args.density,
        gap=args.gap,
    )
    d = report.to_dict()
    if args.json:
        from core.cli.jsonout import print_json

        print_json(d)  # one strict JSON object (non-finite numbers as null), like every --json
    else:
        sys.stdout.write(format_report(d))
    return 0 if report.holds else 1


def _f(v, fmt: str = ".4g", none: str = "n/a") -> str:
    return none if v is None else format(v, fmt)


def format_report(d: dict) -> str:
    from core.physics.stability import verdict_line

    support = "floor under the lowest points" if d["ground"] else f"parts {', '.join(map(str, d['held']))} held"
    slope = d["energy_slope"]
    lines = [
        f"stability: {verdict_line(d)}",
        f"  up {tuple(round(x, 4) for x in d['up'])}, support: {support}",
        f"  without friction: {'stable' if d['stable_without_friction'] else 'not stable'}"
        + (
            ""
            if slope is None
            else f"; energy slope dU/dlambda = {slope:.6g} (weight x mm per mm of motion; "
            f"{'gravity drives the disassembly' if slope < 0 else 'gravity resists it'})"
        ),
        f"  tilt margin: {_f(d['tilt_margin_deg'], '.2f')} deg"
        + (" (closed form)" if d["motion_unique"] else " (numeric)"),
        f"  contacts: {d['n_contacts']} points, {d['checks']['settled_contacts']} settled, "
        f"{d['n_carrying']} carry force:",
    ]
    for e in d["contact_forces"]:
        a, b = e["labels"]
        lines.append(
            f"    {a} - {b}: normal {e['normal_force']:.4g}, friction {e['friction_force']:.4g}, "
            f"{e['carrying']} of {e['points']} points carry force"
        )
    lines.append(
        f"  play (others held): max rotation {_f(d['max_play_rotation_deg'], '.3g', 'unbounded')} deg, "
        f"max translation {_f(d['max_play_translation_mm'], '.3g', 'unbounded')} mm"
    )
    for pl in d["play"]:
        lines.append(
            f"    part {pl['part']}: rotation {_f(pl['rotation_deg'], '.3g', 'unbounded')} deg, "
            f"translation {_f(pl['translation_mm'], '.3g', 'unbounded')} mm"
        )
    if not d["checks"]["agree"]:
        lines.append("  warning: the closed form and the equilibrium LP disagree on frictionless stability")
    lines.append(f"time: {d['timings']['total']:.3f} s")
    return "\n".join(lines) + "\n"
