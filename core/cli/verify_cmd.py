"""`coordasm verify PARTS.step [MORE ...] [--directions FILE] [--gap MM] [--json]`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from core.cli.jsonout import print_json
from core.io.directions import read_directions


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "verify",
        help="check whether an assembly comes apart by a unique coordinate motion",
        description="Find the contacts between the parts and decide whether the assembly comes apart by exactly "
        "one motion in which all parts move at once (paper Algorithm 1). Exit 0 for yes, 1 for no, "
        "2 for bad input.",
    )
    p.add_argument(
        "parts", nargs="+", metavar="PARTS", help="STEP file with several solids, or several STEP/BREP files"
    )
    p.add_argument("--directions", metavar="FILE", help='JSON {"directions": [[x, y, z], ...]}, one per part')
    p.add_argument(
        "--gap",
        type=float,
        default=0.0,
        metavar="MM",
        help="faces up to this far apart still count as touching (clearance), mm",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from core.io.part_files import check_part_file

    for name in args.parts:  # before the kernel import
        check_part_file(Path(name))
    from core.verifier import verify

    directions = read_directions(args.directions) if args.directions else None
    report = verify(args.parts, directions=directions, gap=args.gap)
    if args.json:
        print_json(report.to_dict())
    else:
        sys.stdout.write(format_report(report.to_dict()))
    return 0 if report.unique_coordinate_motion else 1


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:+.4g}" for x in v) + ")"


def format_report(d: dict) -> str:
    yes = d["unique_coordinate_motion"]
    labels = d.get("labels") or [f"part {k + 1}" for k in range(d["n_parts"])]
    lines = [
        f"verdict: {'YES' if yes else 'NO'} - {d['reason']}",
        f"  deadlock: {_yn(d['deadlock'])}  unique: {_yn(d['unique'])}  coordinate: {_yn(d['coordinate'])}"
        f"  disassembly DOF: {d['dof']}"
        + ("" if d["matches_directions"] is None else f"  matches directions: {_yn(d['matches_directions'])}"),
    ]
    for title, key in (("motion", "motion"), ("a second motion", "escaping_motion")):
        if d.get(key):
            lines.append(
                f"{title} (per part: translation t, rotation w; a point x moves with t + w x x; "
                f"part {d['n_parts']} fixed):"
            )
            for label, tw in zip(labels, d[key]):
                lines.append(f"  {label:<12} t={_fmt(tw[:3])}  w={_fmt(tw[3:])}")
    c = d["contacts"]
    under = {"found": "under the motion found", "requested": "under the requested motion"}.get(
        c["classified_under"], ""
    )
    lines.append(
        f"contacts: {c['total']} points {under}: {c['sliding']} sliding, {c['separating']} separating, "
        f"{c['blocking']} blocking"
    )
    for pair, counts in c.get("by_pair", {}).items():
        lines.append(
            f"  parts {pair}: {counts['sliding']} sliding, {counts['separating']} separating, "
            f"{counts['blocking']} blocking"
        )
    if "requested" in c:
        r = c["requested"]
        lines.append(
            f"  under the requested motion: {r['sliding']} sliding, {r['separating']} separating, "
            f"{r['blocking']} blocking"
        )
    for u in d.get("unsupported_contacts", []):
        lines.append(f"  unsupported curved contact: {u}")
    if "timings" in d:
        t = d["timings"]
        lines.append(f"time: {t['total']:.3f} s (contacts {t['contacts']:.3f} s, kinematics {t['kinematics']:.3f} s)")
    return "\n".join(lines) + "\n"


def _yn(b) -> str:
    return "yes" if b else "no"
