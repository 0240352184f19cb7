"""`coordasm explore SHAPE [MEMBERS ...] --parts K[,K2...] --out DIR [options]`: many designs on Dask, ranked.

Exit 0: the run finished (the table, the Pareto folders and the contact sheet are in DIR); 1: no valid
design among the candidates; 2: bad input (one line on stderr, nothing started); 130: Ctrl-C (every
finished result kept in DIR; continue with --resume).
"""

from __future__ import annotations

import argparse
import json
import sys

from core.errors import InputError


def _ints(flag: str, text: str) -> list[int]:
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{flag} {text!r}: give whole numbers separated by commas, e.g. 3,4") from None


def _vector(flag: str, text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        v = []
    if len(v) != 3:
        raise InputError(f"{flag} {text!r}: give a direction as X,Y,Z, e.g. 0,0,1")
    return v


def register(sub: argparse._SubParsersAction) -> None:
    from core.cli.design_cmd import _one_line_errors
    from core.explore.ranking import DEFAULT_OBJECTIVES, OBJECTIVES

    p = sub.add_parser(
        "explore",
        help="run many complete designs of a shape on Dask and rank them",
        description="Try direction sets (presets, their rotations, random well-spread sets; for members their "
        "axes and neighbouring sets), seeds and teeth per pair, each a complete verified design run "
        "in a Dask worker. Writes DIR/results.parquet and .csv (one row per candidate), "
        "DIR/designs/ID/ (every valid design), DIR/pareto/NN-ID/ (the Pareto set over the "
        "objectives, best first) and DIR/contact_sheet.png. Exit 0 done, 1 no valid design, 2 bad "
        "input, 130 interrupted (results kept; continue with --resume).",
    )
    p.add_argument(
        "shape",
        metavar="SHAPE",
        help="STEP, BREP, STL, OBJ or PLY file or a built-in shape name; "
        "with MEMBERS: the first member's STEP file; or a gallery joint (joint_l, ...): its members",
    )
    p.add_argument("members", nargs="*", metavar="MEMBERS", help="more member files: explore a joint of members")
    p.add_argument(
        "--parts",
        default=None,
        metavar="K[,K2...]",
        help="part count(s) to try (needed for a shape; members give one part each)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the results (created)")
    p.add_argument("--budget", type=int, default=20, metavar="N", help="complete designs to run (default 20)")
    p.add_argument(
        "--objective",
        default=",".join(DEFAULT_OBJECTIVES),
        metavar="LIST",
        help=f"comma-separated objectives of the Pareto set, first = primary (default "
        f"{','.join(DEFAULT_OBJECTIVES)}); among {', '.join(OBJECTIVES)}",
    )
    p.add_argument("--seeds", default="0,1", metavar="S[,S2...]", help="kinematic seeds to try (default 0,1)")
    p.add_argument(
        "--teeth",
        default="3,4",
        metavar="M[,M2...]",
        help="teeth (sliding faces) per neighbouring pair to try (design's --teeth-per-pair; default 3,4)",
    )
    p.add_argument("--process", choices=("cnc3",), default=None, help="fabrication process of every design")
    p.add_argument("--tool-radius", type=float, default=None, metavar="R", help="cnc3 end mill radius (mm)")
    p.add_argument(
        "--up",
        default=None,
        metavar="X,Y,Z",
        help="the designs' up direction for the stability metrics mu* and holds (default 0,0,1)",
    )
    p.add_argument(
        "--friction", type=float, default=None, metavar="MU", help="Coulomb friction for 'holds' (design's default 0.4)"
    )
    p.add_argument("--clearance", type=float, default=0.0, metavar="MM", help="play between mating faces (mm)")
    p.add_argument("--units", default="mm", metavar="U", help="unit of mesh/BREP files: mm (default), cm, m, in")
    p.add_argument(
        "--mesh-faces",
        type=int,
        default=5000,
        metavar="N",
        help="decimate meshes to about N triangles (more while > 0.2 %% off)",
    )
    p.add_argument("--rng-seed", type=int, default=0, metavar="S", help="seed of the random direction sets")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="W",
        help="local worker processes, one thread each (default: the machine's cores)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="use a running Dask cluster (`dask scheduler` + `dask worker`) instead",
    )
    p.add_argument("--resume", action="store_true", help="continue DIR: skip candidates already in its table")
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object (table, Pareto set, sheet, times)")
    _one_line_errors(p, "explore")
    p.set_defaults(handler=run)


def format_summary(res) -> str:
    from core.explore.ranking import describe

    lines = [
        f"{res.new} designs run, {res.skipped} resumed from the table, {res.failed} failed; "
        f"{sum(1 for r in res.rows if r.get('valid'))} of {len(res.rows)} valid",
        f"table: {res.out / 'results.parquet'} (and results.csv)",
        f"Pareto set over {', '.join(res.objectives)}:",
    ]
    for r, f in zip(res.pareto, res.folders):
        lines.append(
            f"  {res.out / f}: K={r['parts']} {r['source']}, seed {r['seed']}, teeth {r['max_faces']}: "
            f"{describe(r, res.objectives)}"
        )
    if res.sheet:
        lines.append(f"contact sheet: {res.sheet}")
    lines.append(f"time: {res.wall:.1f} s wall, client CPU {res.client_cpu:.1f} s, workers' CPU {res.worker_cpu:.1f} s")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    import core.explore as ex

    from core.joints.cli import wants_members
    from core.joints.gallery import GALLERY

    shapes = [args.shape, *args.members]
    members = None
    if wants_members(shapes):
        members = GALLERY[shapes[0]]() if len(shapes) == 1 else shapes
    parts = _ints("--parts", args.parts) if args.parts is not None else None
    try:
        res = ex.explore(
            None if members else args.shape,
            members,
            parts=parts,
            out=args.out,
            budget=args.budget,
            objectives=args.objective,
            process=args.process,
            tool_radius=args.tool_radius,
            up=_vector("--up", args.up),
            friction=args.friction,
            clearance=args.clearance,
            seeds=_ints("--seeds", args.seeds),
            teeth=_ints("--teeth", args.teeth),
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            rng_seed=args.rng_seed,
            units=args.units,
            mesh_faces=args.mesh_faces,
            progress=not args.quiet,
        )
    except ex.ExploreInterrupted as stop:
        r = stop.result
        print(
            f"coordasm explore: interrupted; {len(r.rows)} finished results kept in {r.out} (continue with --resume)",
            file=sys.stderr,
        )
        return 130
    if args.json:
        from core.jsonable import plain

        json.dump(res.to_dict(), sys.stdout, indent=1, default=plain)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(format_summary(res))
    return 0 if res.pareto else 1
