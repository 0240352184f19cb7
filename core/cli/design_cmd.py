"""`coordasm design SHAPE (--directions FILE | --preset NAME | --parts K) --out DIR [options]`.

Exit 0: a valid design was written; 1: no valid design (nothing written, the reason on stderr);
2: bad input (one line on stderr, nothing written).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from core.cli.usage import one_line_usage_errors as _one_line_errors
from core.api_args import DEFAULT_TEETH_PER_PAIR, TEETH_PER_PAIR_MAX, TEETH_PER_PAIR_MIN
from core.errors import InputError

DEFAULT_FORMATS = "step"


def add_design_options(p: argparse.ArgumentParser) -> None:
    """Options shared by `design` and `demo`."""
    p.add_argument(
        "--teeth-per-pair",
        type=int,
        default=None,
        metavar="M",
        help=f"most teeth per neighbouring pair the search may use, {TEETH_PER_PAIR_MIN}..{TEETH_PER_PAIR_MAX} "
        f"(default {DEFAULT_TEETH_PER_PAIR}; fingers across a thin wall: as many as fit)",
    )
    p.add_argument("--max-faces", type=int, default=None, metavar="M", help="deprecated old name of --teeth-per-pair")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed of the search (default 0)")
    p.add_argument(
        "--clearance",
        type=float,
        default=0.0,
        metavar="MM",
        help="play between mating faces in mm (each face moves back by half; default 0)",
    )
    p.add_argument(
        "--fillet",
        type=float,
        default=0.0,
        metavar="MM",
        help="round edges that keep the motion with this radius in mm (default 0: none)",
    )
    p.add_argument(
        "--process",
        default="default",
        metavar="P",
        help="fabrication process the design is chosen for: default, or cnc3 (each part cut alone on a "
        "3-axis machine with a flat end mill; needs --tool-radius; writes DIR/cnc/part_N.step)",
    )
    p.add_argument(
        "--tool-radius",
        type=float,
        default=None,
        metavar="MM",
        help="cnc3: radius of the flat end mill in mm (teeth >= 2R + C wide, inside corners rounded R)",
    )
    p.add_argument(
        "--max-setups",
        type=int,
        default=None,
        metavar="N",
        help="cnc3: most setups (tool-axis directions) per part, 1..6 (default 3)",
    )
    p.add_argument(
        "--min-thickness",
        type=float,
        default=None,
        metavar="MM",
        help="thinnest material the cut may make, in mm (default 2 %% of the bounding-box diagonal)",
    )
    p.add_argument(
        "--allow-thin",
        action="store_true",
        help="write a design that breaks the thin-material rule (the summary says where it is thin)",
    )
    p.add_argument(
        "--formats",
        default=DEFAULT_FORMATS,
        metavar="LIST",
        help="comma-separated extra outputs among step,iges,stl,3mf (assembly.step is always written)",
    )
    p.add_argument(
        "--explode",
        type=float,
        default=None,
        metavar="MM",
        help="also write assembly_exploded.step with the parts moved this far along their directions",
    )
    p.add_argument(
        "--mesh-faces",
        type=int,
        default=5000,
        metavar="N",
        help="decimate mesh inputs to about N triangles, more while the STEP would deviate > 0.2 %% (default 5000)",
    )
    p.add_argument(
        "--up",
        default=None,
        metavar="X,Y,Z",
        help="the design's upward direction for its stability section (default 0,0,1); given, with "
        "--friction, candidates that hold come first, lower mu* better. Negative: --up=-1,0,0",
    )
    p.add_argument(
        "--friction",
        type=float,
        default=None,
        metavar="MU",
        help="Coulomb mu for the stability verdict (default 0.4); given, candidates are ranked by it",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object (paths, valid, verification, timings)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "design",
        help="split a solid into parts that come apart by one coordinate motion",
        description="Split SHAPE into K parts joined by planar contact faces so that the assembly comes apart by "
        "exactly one motion (every part along its own direction at once). Writes DIR/assembly.step "
        "(one named, coloured solid per part) and DIR/design.json. Exit 0 valid design written, 1 no "
        "valid design (nothing written), 2 bad input.",
    )
    p.add_argument(
        "shape",
        metavar="SHAPE",
        nargs="+",
        help="STEP, BREP, STL, OBJ or PLY file, or a built-in shape name (sphere, torus, bowl, ...); or "
        "2-6 member files (one solid each, one part per member) or a gallery joint (joint_l, ...)",
    )
    p.add_argument(
        "--directions",
        metavar="FILE",
        help='JSON {"directions": [[x, y, z], ...]}, one per part (the built-in beam nodes joint_corner3, '
        "joint_cross4, joint_post4 and joint_tetra4 default to their beams' axes)",
    )
    p.add_argument("--preset", metavar="NAME", help="planar3, tetra4, octa6 or sphereN (N evenly spread directions)")
    p.add_argument(
        "--parts",
        type=int,
        metavar="K",
        help="K evenly spread directions; with --directions or --preset: the part count they must have",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="folder to write into (created)")
    p.add_argument(
        "--protect",
        nargs="+",
        metavar="X,Y,Z[,R]",
        default=None,
        help="protected regions: points x,y,z or balls x,y,z,r (mm) that cuts should avoid",
    )
    p.add_argument("--units", default="mm", metavar="U", help="unit of mesh/BREP files: mm (default), cm, m, in")
    p.add_argument(
        "--stage",
        choices=("kinematic", "full"),
        default="full",
        help="kinematic: contact model only (design.json); full (default): B-rep parts too",
    )
    p.add_argument(
        "--mode",
        choices=("fast", "de"),
        default="fast",
        help="kinematic search: fast (default) or de (the paper's differential evolution, slower)",
    )
    p.add_argument(
        "--allow-self-intersection",
        action="store_true",
        help="use a mesh whose triangles cross each other instead of refusing it (cuts there may fail)",
    )
    add_design_options(p)
    _one_line_errors(p, "design")
    p.set_defaults(handler=run)


def parse_protect(items: list[str] | None) -> list[dict[str, Any]] | None:
    """--protect items "x,y,z" (a point) or "x,y,z,r" (a ball), mm -> region dicts for the kinematic stage."""
    if not items:
        return None
    out: list[dict[str, Any]] = []
    for item in items:
        try:
            vals = [float(v) for v in item.split(",")]
        except ValueError:
            raise InputError(
                f"--protect {item!r}: give x,y,z or x,y,z,r in mm (a point or ball cuts should avoid)"
            ) from None
        if len(vals) not in (3, 4) or not all(abs(v) < float("inf") for v in vals) or (len(vals) == 4 and vals[3] <= 0):
            raise InputError(f"--protect {item!r}: give three or four finite numbers x,y,z[,r] with r > 0 (mm)")
        out.append({"center": vals[:3], "radius": vals[3]} if len(vals) == 4 else {"center": vals[:3]})
    return out


def parse_formats(text: str) -> list[str]:
    from core.io.export import EXPORT_FORMATS

    fmts = [f.strip().lower() for f in str(text).split(",") if f.strip()]
    bad = [f for f in fmts if f not in EXPORT_FORMATS]
    if bad:
        raise InputError(f"--formats: unknown format(s) {', '.join(bad)}; choose from {', '.join(EXPORT_FORMATS)}")
    return fmts


def resolve_cli_directions(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments for core.design: exactly one of directions / preset / parts."""
    from core.io.directions import read_directions

    if args.directions and args.preset:
        raise InputError("give either --directions or --preset, not both")
    if args.directions:
        d = read_directions(args.directions)
        if args.parts is not None and len(d) != args.parts:
            raise InputError(
                f"the directions file {args.directions} has {len(d)} directions but --parts is "
                f"{args.parts}; give one direction per part"
            )
        return {"directions": d}
    if args.preset:
        if args.parts is not None:
            from core.kinematic_design.presets import preset_directions

            n = len(preset_directions(args.preset))
            if n != args.parts:
                raise InputError(f"preset {args.preset} has {n} directions but --parts is {args.parts}")
        return {"preset": args.preset}
    if args.parts is not None:
        return {"parts": args.parts}
    from core.pipeline import own_directions

    if own_directions(args.shape[0]) is not None:
        return {}  # core.design takes the built-in shape's own directions
    raise InputError("give the directions: --directions FILE, --preset NAME or --parts K")


def preflight(args: argparse.Namespace) -> tuple[list[str], Any]:
    """(formats, OutDirPlan): the checks that need no shape, run before OCCT is even imported, so a bad
    --formats, --explode or --out is refused in a fraction of a second and costs nothing."""
    from core.io.outdir import check_out_dir

    fmts = parse_formats(args.formats)
    if args.explode is not None and not (math.isfinite(args.explode) and args.explode > 0):
        raise InputError(f"--explode must be a finite positive distance in mm, got {args.explode}")
    return fmts, check_out_dir(args.out)


def run_design(
    shape,
    dir_kwargs: dict[str, Any],
    args: argparse.Namespace,
    *,
    stage: str = "full",
    units: str = "mm",
    protect=None,
    allow_self_intersection: bool = False,
    mode: str = "fast",
    checked: tuple[list[str], Any] | None = None,
) -> int:
    """Run the pipeline and export; shared by `design` and `demo`.  Returns the exit code.
    checked: what `preflight(args)` returned, when the caller ran it already."""
    from core import design  # a list of members goes to core.joints.design_members
    from core.cli.jsonout import print_json
    from core.io.outdir import replaced_note
    from core.pipeline import DesignFailed

    fmts, plan = checked or preflight(args)
    out = plan.path
    try:
        result = design(
            shape,
            **dir_kwargs,
            teeth_per_pair=cli_teeth_per_pair(args),
            seed=args.seed,
            clearance=args.clearance,
            fillet=args.fillet,
            protect=protect,
            units=units,
            stage=stage,
            mesh_faces=args.mesh_faces,
            allow_self_intersection=allow_self_intersection,
            mode=mode,
            process=args.process,
            tool_radius=args.tool_radius,
            max_setups=args.max_setups,
            **stability_options(args),
            min_thickness=args.min_thickness,
            allow_thin=args.allow_thin,
        )
    except DesignFailed as exc:
        summary = exc.result.summary()
        if args.json:
            print_json({"out": None, "written": {}, **summary})
        print(
            f"coordasm {args.command}: no valid design, nothing written: {thin_hint(str(exc), args)}", file=sys.stderr
        )
        return 1
    written = result.export(out, formats=fmts, explode=args.explode, plan=plan)
    for line in [replaced_note(plan, result.record["written"]), *result.summary()["warnings"]]:
        if line:
            print(f"coordasm {args.command}: {line}", file=sys.stderr)
    if args.json:
        print_json({"out": str(out), "written": written, **result.summary()})
    else:
        sys.stdout.write(format_summary(result, written, out))
    return 0


def stability_options(args: argparse.Namespace) -> dict[str, Any]:
    """core.design's up / friction / rank_stability from --up and --friction (ranking when either is given)."""
    from core.cli.stability_cmd import parse_vector

    up = parse_vector(args.up, "--up") if args.up is not None else getattr(args, "report_up", None)
    friction = 0.4 if args.friction is None else args.friction
    return {"up": up, "friction": friction, "rank_stability": args.up is not None or args.friction is not None}


def format_summary(result, written: dict[str, Any], out: Path) -> str:
    t = result.record.get("timings", {})
    lines = [
        f"{'valid' if result.valid else 'NOT valid'} design of {len(result.directions)} parts "
        f"({result.stage} stage): {result.reason}"
    ]
    fil = result.summary()["fillet"]
    if fil:
        lines.append(
            f"fillets: {fil['filleted_edges']} of {fil['requested_edges']} edges rounded at {fil['radius']:g} mm"
        )
    for p, d, stays in zip(result.parts, result.directions, result.record["held"]):
        motion = " (stays put: zero direction)" if stays else f", moves along {unit_text(d)}"
        lines.append(f"  {p.label}: volume {p.volume:.6g} mm^3{motion}")
    if result.machining is not None:
        from core.process.cnc3 import format_machining

        lines.extend(format_machining(result.machining))
    if result.record.get("stability"):
        from core.physics.design_section import summary_line

        lines.append(summary_line(result.record["stability"]))
    from core.fabrication.holding import holding_summary

    lines.extend(holding_summary(result.record.get("holding")))
    from core.kinematic_design.thin_aware import centre_summary

    lines.extend(centre_summary(result.record.get("centre_search")))
    thin = result.record.get("thin_material")
    if thin:
        worst = max((p["share"] for p in thin["parts"]), default=0.0)
        lines.append(
            f"thin material (< {thin['tau']:.3g} mm): "
            + (
                f"within the rule (largest part share {100 * worst:.1f} %, input {100 * thin['input_share']:.1f} %)"
                if thin["ok"]
                else f"BREAKS the rule, allowed by --allow-thin: {thin['where']}"
            )
        )
    lines.append(f"wrote into {out.resolve()}:")
    for kind, value in written.items():
        for path in value if isinstance(value, list) else [value]:
            lines.append(f"  {path}")
    lines.append("time: " + ", ".join(f"{k} {v:.2f} s" for k, v in t.items()))
    return "\n".join(lines) + "\n"


def unit_text(d) -> str:
    """A part's direction as the summary gives it: the unit vector to 3 digits ("[0.707, 0.707, 0]")."""
    top = max(abs(float(c)) for c in d)
    u = [float(c) / top for c in d]  # first: the norm of [1e300, 0, 0] overflows
    n = math.hypot(*u)
    return "[" + ", ".join(f"{c / n + 0.0:.3g}" for c in u) + "]"


def cli_teeth_per_pair(args: argparse.Namespace) -> int | None:
    """--teeth-per-pair, or its deprecated alias --max-faces (one warning line on stderr); core.design checks it."""
    if args.max_faces is None:
        return args.teeth_per_pair
    if args.teeth_per_pair is not None:
        raise InputError("give --teeth-per-pair only; --max-faces is its deprecated old name")
    print(f"coordasm {args.command}: --max-faces is deprecated; use --teeth-per-pair", file=sys.stderr)
    return args.max_faces


def run(args: argparse.Namespace) -> int:
    checked = preflight(args)  # the member path below imports build123d (seconds)
    from core.joints.cli import member_inputs, wants_members

    if wants_members(args.shape):
        shape, dir_kwargs = member_inputs(args)
    else:
        shape, dir_kwargs = args.shape[0], resolve_cli_directions(args)
    return run_design(
        shape,
        dir_kwargs,
        args,
        stage=args.stage,
        units=args.units,
        protect=parse_protect(args.protect),
        allow_self_intersection=args.allow_self_intersection,
        mode=args.mode,
        checked=checked,
    )


def thin_hint(reason: str, args) -> str:
    """`reason` led by the two flags that change the outcome when the thin-material rule refused the parts
    (the workbench says the same with its MinThickness / AllowThin: coordasm_wb/objects/thin.py)."""
    from core.fabrication.thickness import refused_by_thin_rule

    if not refused_by_thin_rule(reason):
        return reason
    now = "2 % of the diagonal" if args.min_thickness is None else f"{args.min_thickness:g} mm"
    return (
        f"the thin-material rule refused the parts: lower --min-thickness (now {now}) or add --allow-thin to "
        f"write them and see where they are thin; {reason}"
    )
