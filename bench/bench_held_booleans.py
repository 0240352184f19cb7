"""Every boolean of a held node's design: where it is called, its operands' faces and its CPU, default process
against cnc3; and (--replay) the same booleans again under OCCT's options, with their CPU and whether each
result is bit for bit the one build123d's call made.

Table 1, per joint and process: per call site in core/ (file:line:function) and operation, the booleans'
count, CPU s (build123d's Shape._bool_op: OCCT's Build and its UnifySameDomain clean) and faces per boolean
(arguments + tools), dearest first; one core.design after a warm-up design.
Table 2 (--replay): the operands of every boolean of that design, saved as B-rep text just before it ran,
are read back and the boolean rebuilt with one option changed: OCCT's thread pool off (serial), oriented
boxes in the interference filter (OBB), non-destructive, no inverted-solid check, the gluing option
(GlueShift; only valid where operands merely touch), in alternation for --runs rounds.  "equal" counts the
results whose B-rep text (17 digits) is the default's.  The replay's CPU is of the booleans alone, outside
the design (docs/design.md 17.21 says why that is not the design's CPU).
Run:  .venv/bin/python bench/bench_held_booleans.py [--only joint_post4_two_heights,joint_post2] [--replay]
      [--runs 3] [--tool-radius 3] [--clearance 0.2]
"""

from __future__ import annotations

import argparse
import collections
import statistics
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOINTS = ["joint_post4_two_heights", "joint_post2"]
OPTIONS = {  # name -> what is set on the operation besides its arguments and tools
    "default (parallel)": {},
    "serial": {"parallel": False},
    "OBB": {"obb": True},
    "non-destructive": {"non_destructive": True},
    "no inverted check": {"check_inverted": False},
    "glue shift": {"glue": True},
}


def _faces(shapes) -> int:
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    n = 0
    for s in shapes:
        m = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(s.wrapped, TopAbs_FACE, m)
        n += m.Extent()
    return n


def _call_site() -> str:
    """The innermost frame in core/ that asked for the boolean."""
    for frame in reversed(traceback.extract_stack()):
        if "/core/" in frame.filename:
            return f"{frame.filename.split('/core/')[-1]}:{frame.lineno}:{frame.name}"
    return "?"


class Recorder:
    """Wraps build123d's Shape._bool_op: per boolean (operation, call site, faces, CPU s), and with
    keep_operands the operands' B-rep text as they were before it ran."""

    def __init__(self, keep_operands: bool) -> None:
        from build123d.topology import shape_core

        self.rows: list[tuple[str, str, int, float]] = []
        self.operands: list[tuple[type, list[str], list[str]]] = []
        self.keep = keep_operands
        self._module = shape_core
        self._orig = shape_core.Shape._bool_op

    def __enter__(self) -> Recorder:
        orig, rec = self._orig, self

        def logged(shape, args, tools, operation):
            args, tools = list(args), list(tools)
            real = bool(tools) and all(a._wrapped is not None for a in args)
            if real and rec.keep:
                rec.operands.append(
                    (type(operation), [_text(a.wrapped) for a in args], [_text(t.wrapped) for t in tools])
                )
            faces = _faces(args + tools) if real else 0
            c0 = time.process_time()
            out = orig(shape, args, tools, operation)
            if real:
                name = type(operation).__name__.replace("BRepAlgoAPI_", "")
                rec.rows.append((name, _call_site(), faces, time.process_time() - c0))
            return out

        self._module.Shape._bool_op = logged
        return self

    def __exit__(self, *exc) -> None:
        self._module.Shape._bool_op = self._orig


def _text(shape) -> str:
    from OCP.BRepTools import BRepTools

    with tempfile.NamedTemporaryFile("r", suffix=".brep") as f:
        BRepTools.Write_s(shape, f.name)
        return Path(f.name).read_text()


def _shape(text: str):
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    with tempfile.NamedTemporaryFile("w", suffix=".brep") as f:
        f.write(text)
        f.flush()
        shape = TopoDS_Shape()
        BRepTools.Read_s(shape, f.name, BRep_Builder())
    return shape


def _rebuild(kind: type, args: list[str], tools: list[str], opts: dict) -> tuple[float, str]:
    """(CPU s, result's B-rep text) of one boolean rebuilt from its operands' text with opts set."""
    from OCP.BOPAlgo import BOPAlgo_GlueEnum
    from OCP.TopTools import TopTools_ListOfShape

    def listed(texts):
        out = TopTools_ListOfShape()
        for t in texts:
            out.Append(_shape(t))
        return out

    op = kind()
    op.SetArguments(listed(args))
    op.SetTools(listed(tools))
    op.SetRunParallel(opts.get("parallel", True))
    op.SetUseOBB(opts.get("obb", False))
    op.SetNonDestructive(opts.get("non_destructive", False))
    op.SetCheckInverted(opts.get("check_inverted", True))
    if opts.get("glue"):
        op.SetGlue(BOPAlgo_GlueEnum.BOPAlgo_GlueShift)
    c0 = time.process_time()
    op.Build()
    return time.process_time() - c0, _text(op.Shape())


def site_table(joint: str, process: str, rows: list, total: float) -> None:
    per = collections.defaultdict(lambda: [0, 0.0, 0])
    for name, site, faces, cpu in rows:
        row = per[(name, site)]
        row[0], row[1], row[2] = row[0] + 1, row[1] + cpu, row[2] + faces
    spent = sum(r[3] for r in rows)
    print(f"\n{joint}, {process}: {len(rows)} booleans, {spent:.2f} s CPU of the design's {total:.2f} s")
    print(f"{'cpu s':>6s} {'n':>4s} {'op':7s} {'faces/op':>8s}  call site")
    for (name, site), (n, cpu, faces) in sorted(per.items(), key=lambda kv: -kv[1][1]):
        print(f"{cpu:6.2f} {n:4d} {name:7s} {faces / n:8.1f}  {site}")


def replay_table(joint: str, process: str, operands: list, runs: int) -> None:
    cpu: dict[str, list[float]] = {k: [] for k in OPTIONS}
    equal: dict[str, int] = dict.fromkeys(OPTIONS, 0)
    reference: list[str] = []
    for r in range(runs):  # the options alternate within each round: all see the same load
        for name, opts in OPTIONS.items():
            spent = 0.0
            for i, (kind, args, tools) in enumerate(operands):
                c, text = _rebuild(kind, args, tools, opts)
                spent += c
                if r == 0 and not opts:
                    reference.append(text)
                elif r == 0:
                    equal[name] += text == reference[i]
            cpu[name].append(spent)
    print(f"\n{joint}, {process}: its {len(operands)} booleans replayed, CPU s (medians of {runs})")
    print(f"{'option':20s} {'cpu s':>6s} {'equal':>9s}  runs")
    for name in OPTIONS:
        same = len(operands) if not OPTIONS[name] else equal[name]
        runs_s = " ".join(f"{x:.2f}" for x in cpu[name])
        print(f"{name:20s} {statistics.median(cpu[name]):6.2f} {same:4d}/{len(operands):<4d}  {runs_s}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(JOINTS), help="comma list of gallery joints (held-node route)")
    ap.add_argument("--replay", action="store_true", help="replay the booleans under OCCT's options")
    ap.add_argument("--runs", type=int, default=3, help="replay rounds")
    ap.add_argument("--tool-radius", type=float, default=3.0)
    ap.add_argument("--clearance", type=float, default=0.2)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    import core
    from core.joints.gallery import GALLERY

    default = {"clearance": a.clearance}
    processes = {"default": default, "cnc3": default | {"process": "cnc3", "tool_radius": a.tool_radius}}
    for joint in [j for j in a.only.split(",") if j]:
        for process, options in processes.items():
            core.design(GALLERY[joint](), **options)  # warm-up: lazy imports, first-call caches
            with Recorder(keep_operands=False) as rec:
                c0 = time.process_time()
                core.design(GALLERY[joint](), **options)
                total = time.process_time() - c0
            site_table(joint, process, rec.rows, total)
            if a.replay:  # another design, its operands saved (the saving is not in the table's CPU)
                with Recorder(keep_operands=True) as rec:
                    core.design(GALLERY[joint](), **options)
                replay_table(joint, process, rec.operands, a.runs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
