"""`coordasm cnc3 PARTS ... --shape SHAPE --tool-radius MM [--clearance MM] [--setups FILE] [--max-setups N] [--json]`:
can a 3-axis router cut these parts (core.fabrication.cnc3)?"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from core.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "cnc3",
        help="check that each part can be cut on a 3-axis router with a flat end mill",
        description="Judge every face the cut made (faces not on the input shape's surface): in one of the part's "
        "setups (tool axes, the tool coming from +d) it must be a floor, a wall or a round of radius >= "
        "the tool's, reachable from +d; no sharp inside corner along a tool axis, no slot narrower than "
        "2R + C, no tooth thinner than 2R. Exit 0 when every part passes, 1 when one does not, 2 for "
        "bad input.",
    )
    p.add_argument(
        "parts", nargs="+", metavar="PARTS", help="STEP file with several solids, or several STEP/BREP files"
    )
    p.add_argument(
        "--shape",
        required=True,
        metavar="SHAPE",
        help="the input shape the parts were cut from (file or built-in name): faces on its surface are not cut faces",
    )
    p.add_argument("--tool-radius", type=float, required=True, metavar="MM", help="flat end mill radius R, mm")
    p.add_argument("--clearance", type=float, default=0.0, metavar="MM", help="gap C between mating parts, mm")
    p.add_argument(
        "--setups",
        metavar="FILE",
        help='JSON {"setups": [[[x, y, z], ...] per part]}, or a design.json whose parts carry '
        '"machining": {"setups": ...}; without it the fewest setups are proposed per part',
    )
    p.add_argument("--max-setups", type=int, default=3, metavar="N", help="most setups to propose per part (default 3)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(handler=run)


def read_setups(path: str, n_parts: int) -> list:
    """Per-part setup lists from a setups file or a design.json."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"setups file {p} does not exist")
    try:
        data = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"setups file {p} is not valid JSON ({exc})") from None
    if isinstance(data, dict) and isinstance(data.get("setups"), list):
        setups = data["setups"]
    elif (
        isinstance(data, dict)
        and isinstance(data.get("parts"), list)
        and all(
            isinstance(q, dict) and isinstance(q.get("machining"), dict) and "setups" in q["machining"]
            for q in data["parts"]
        )
    ):
        setups = [q["machining"]["setups"] for q in data["parts"]]
    else:
        raise InputError(
            f'setups file {p} must hold {{"setups": [[[x, y, z], ...], ...]}} (one list per part) or be '
            'a design.json whose parts have "machining": {"setups": ...}'
        )
    if len(setups) != n_parts:
        raise InputError(f"setups file {p} has {len(setups)} setup lists for {n_parts} parts; give one per part")
    return setups


def run(args: argparse.Namespace) -> int:
    from core.fabrication import check_assembly, propose_setups
    from core.io.parts import load_parts
    from core.io.shape_input import load_shape

    parts = load_parts(args.parts)
    shape = load_shape(args.shape).solid
    if args.max_setups < 1:
        raise InputError(f"--max-setups must be an integer >= 1, got {args.max_setups}")
    solids = [q.solid for q in parts]
    if args.setups:
        setups = read_setups(args.setups, len(solids))
    else:
        setups = [propose_setups(s, shape, args.tool_radius, args.max_setups) for s in solids]
        # a part with no cut face needs no setup; the check still wants one axis to judge it in
        setups = [s if len(s) else [[0.0, 0.0, 1.0]] for s in setups]
    report = check_assembly(solids, shape, setups, args.tool_radius, args.clearance)
    d = report.to_dict()
    for entry, q in zip(d["parts"], parts):
        entry["label"] = q.label
    if args.json:
        from core.cli.jsonout import print_json

        print_json(d)  # one strict JSON object (non-finite numbers as null), like every --json
    else:
        sys.stdout.write(format_report(d))
    return 0 if report.ok else 1


def format_report(d: dict) -> str:
    lines = [
        f"cnc3: {'YES' if d['ok'] else 'NO'} - "
        + ("every part can be cut" if d["ok"] else "some parts cannot be cut as they are")
    ]
    for k, q in enumerate(d["parts"]):
        setups = ", ".join("[" + ", ".join(f"{x:.4g}" for x in s) + "]" for s in q["setups"])
        per = ", ".join(f"{a:.4g}" for a in q["cut_area_per_setup"])
        lines.append(
            f"part {k + 1} ({q['label']}): {'ok' if q['ok'] else 'NO'}; tool radius {q['tool_radius']:.4g} mm, "
            f"setups {setups}; cut area {q['cut_area']:.4g} mm^2 (per setup: {per})"
        )
        lines.extend(f"  {line}" for line in q["problems"])
    return "\n".join(lines) + "\n"
