"""`coordasm demo`: the paper's three-piece BUNNY (Fig. 1) end to end, with no arguments.

The mesh is Resources/examples/bunny.obj (the Stanford bunny, holes filled, 3,000 triangles, mm; made by
scripts/make_bundled_bunny.py).  The bunny stands with +y up.  The three directions lie in the bunny's
x-y plane, 120 degrees apart: the head and ears come off upward (+y), the front and the back of the body
slide out down and to either side.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from core.errors import InputError

BUNNY = Path(__file__).resolve().parents[2] / "Resources" / "examples" / "bunny.obj"
BUNNY_DIRECTIONS = [[0.0, 1.0, 0.0], [-0.8660254037844386, -0.5, 0.0], [0.8660254037844386, -0.5, 0.0]]
DEFAULT_OUT = "coordasm-demo"


def register(sub: argparse._SubParsersAction) -> None:
    from core.cli.design_cmd import _one_line_errors, add_design_options

    p = sub.add_parser(
        "demo",
        help="design the three-piece bunny of the paper end to end and say where it wrote what",
        description="Design a 3-part coordinate-motion bunny from the bundled Stanford-bunny mesh "
        f"({BUNNY.name}) and write it to ./{DEFAULT_OUT}/ (or --out). No arguments needed.",
    )
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help=f"folder to write into (default ./{DEFAULT_OUT})")
    add_design_options(p)
    # the bunny stands with +y up: its stability section uses that (without ranking by it)
    p.set_defaults(formats="step,stl", explode=60.0, report_up=[0.0, 1.0, 0.0])
    _one_line_errors(p, "demo")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from core.cli.design_cmd import run_design

    if not BUNNY.is_file():
        raise InputError(
            f"the bundled bunny {BUNNY} is missing; reinstall CoordAsm or run scripts/make_bundled_bunny.py"
        )
    # with --json stdout carries only the JSON object
    print(
        f"designing a 3-part bunny from {BUNNY} (directions {BUNNY_DIRECTIONS}) ...",
        flush=True,
        file=sys.stderr if args.json else sys.stdout,
    )
    return run_design(str(BUNNY), {"directions": BUNNY_DIRECTIONS}, args, stage="full", units="mm")
