"""Where the wall time of one `coordasm design JOINT --process cnc3 --tool-radius 3 --clearance 0.2` (or any
`--command "design ..."`) goes: when each stage starts and ends, in the process and in its forked children (the
measured gaps, the cnc3 checker: core.side_process; the fillet attempts: core.realize.attempts), and how long the
process waits for them (docs/design.md sections 17.14, 17.19).

The stages are wrappers installed around the functions named in STAGES before the command runs (as the
`coordasm` entry point runs it: core.cli.console's GC thresholds, main()); each start and end is one line in a
shared log (wall seconds since this interpreter started, the process's own CPU seconds, its pid), printed
sorted by time when the command is done.  The code timed is the checkout on PYTHONPATH, so a baseline
checkout is timed by the same script:
Run:  PYTHONPATH=. .venv/bin/python bench/bench_critical_path.py [--joint joint_cabinet] [--extra="..."]
      PYTHONPATH=. .venv/bin/python bench/bench_critical_path.py --command "design sphere --parts 6 --clearance 0.2 --fillet 1"
      PYTHONPATH=/tmp/main .venv/bin/python bench/bench_critical_path.py
Stages a checkout does not have are skipped, so one script times both sides.
"""

from __future__ import annotations

import time

T0 = time.time()  # before the imports: they are the first stage

import argparse  # noqa: E402
import functools  # noqa: E402
import gc  # noqa: E402
import importlib  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

from bench_held_stages import STAGES as DESIGN_STAGES  # noqa: E402  (bench/ is this script's folder)

# (module, function or Class.method, stage): the design's stages (bench_held_stages) and, here, the fork of the
# cnc3 checker, the checker in its child and the export
STAGES = [
    *DESIGN_STAGES,
    ("core.joints.held_design", "held_check", "fork the checker"),
    ("core.fabrication.cnc3", "check_assembly", "cnc3 checker"),
    ("core.pipeline", "DesignResult.export", "export"),
    # the cone route (core.realize.realization's steps, the pipeline's search and checks)
    ("core.pipeline", "search", "kinematic search"),
    ("core.realize.realization", "prescreen_thin", "thin pre-screen"),
    ("core.realize.realization", "repair_predicted_thin", "thin prediction"),
    ("core.realize.realization", "split_and_repair_dihedrals", "nominal split + dihedrals"),
    ("core.realize.realization", "merge_islands", "islands"),
    ("core.realize.realization", "check_tiling", "nominal tiling"),
    ("core.realize.realization", "apply_clearance", "clearance split + tiling"),
    ("core.realize.realization", "check_finite_motion", "finite motion (cone route)"),
    ("core.realize.realization", "apply_rounds", "rounds stage"),
    ("core.realize.part_steps", "_round_meshes", "rounded meshes to the parent"),
    ("core.realize.fillet", "round_radii", "round room"),
    ("core.realize.attempts", "Attempt.__init__", "fork a fillet child"),
    ("core.realize.fillet", "_done_first", "wait for a fillet child"),
    ("core.realize.attempts", "Attempt.finish", "collect a fillet child"),
    ("core.realize.attempts", "fillet_shape", "OCCT fillet"),
    ("core.realize.attempts", "judged", "judge the fillet"),
    ("core.realize.attempts", "_meshed", "mesh + screen the fillet"),
    ("core.realize.realization", "check_self_intersection", "self-crossing check"),
    ("core.realize.realization", "check_thickness", "thin rule"),
    ("core.realize.realization", "record_gaps", "record gaps (waits for the child)"),
    ("core.realize.part_steps", "_mating_gaps", "measured gaps (cone route)"),
    ("core.pipeline", "verify_candidate", "verify final + nominal"),
    ("core.nominal_ahead", "NominalAhead.__call__", "verify nominal (beside the rounds since 17.19)"),
    ("core.contacts.overlap", "overlap_volumes", "overlap screen"),
    ("core.contacts.planar", "detect_contacts", "contact detection"),
    ("core.fabrication.holding", "holding_section", "holding section"),
    ("core.physics.design_section", "design_stability", "stability (cone route)"),
    ("core.physics.design_section", "planar_section", "stability section (a side process since 17.19)"),
]


class Log:
    """Lines "wall cpu pid event" appended to one file by the process and its forked children."""

    def __init__(self, path: Path):
        self.path = path

    def event(self, what: str) -> None:
        line = f"{time.time() - T0:.3f} {time.process_time():.3f} {os.getpid()} {what}\n"
        with open(self.path, "a") as fh:
            fh.write(line)

    def wrap(self, owner, name: str, stage: str) -> None:
        fn = getattr(owner, name)

        @functools.wraps(fn)  # SideTask's wait lines name the task's function
        def timed(*args, **kwargs):
            self.event(f"start {stage}")
            try:
                return fn(*args, **kwargs)
            finally:
                self.event(f"end {stage}")

        setattr(owner, name, timed)

    def wrap_waits(self) -> None:
        """SideTask.result: when the process starts waiting for a child and when it has the answer."""
        from core.side_process import SideTask

        result = SideTask.result

        def waited(task):
            what = getattr(task.fn, "__name__", "task")
            self.event(f"wait for {what}")
            try:
                return result(task)
            finally:
                self.event(f"got {what} (from the child: {task.from_child})")

        SideTask.result = waited  # type: ignore[method-assign]


def install(log: Log) -> None:
    for module, dotted, stage in STAGES:
        try:
            owner = importlib.import_module(module)
        except ModuleNotFoundError:  # a module this checkout does not have (core.nominal_ahead before 17.19)
            continue
        *path, name = dotted.split(".")
        for attr in path:
            owner = getattr(owner, attr)
        if hasattr(owner, name):  # only the stages this checkout has
            log.wrap(owner, name, stage)
    log.wrap_waits()


def table(path: Path) -> None:
    rows = sorted((float(w), float(c), int(p), what) for w, c, p, what in (ln.split(" ", 3) for ln in open(path)))
    parent = rows[0][2]
    print(f"{'wall s':>7s} {'cpu s':>6s}  {'process':8s} event")
    for wall, cpu, pid, what in rows:
        who = "parent" if pid == parent else f"child {pid}"
        print(f"{wall:7.2f} {cpu:6.2f}  {who:8s} {what.strip()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--joint", default="joint_cabinet")
    ap.add_argument("--extra", default="", help="more `coordasm design` flags")
    ap.add_argument(
        "--command", default=None, help='a whole `coordasm` command instead, e.g. "design sphere --parts 6"'
    )
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="critical_path_") as tmp:
        log = Log(Path(tmp) / "events.log")
        # core first, as the entry point imports it: it defers build123d's unused extras (core.deferred_imports)
        import core  # noqa: F401
        from core.cli import GC_OLDER, GC_YOUNG, main as coordasm

        log.event("imported core (build123d with it), core.cli")
        install(log)
        gc.set_threshold(GC_YOUNG, GC_OLDER, GC_OLDER)  # as the entry point (core.cli.console) does
        argv = (
            args.command.split()
            if args.command
            else ["design", args.joint, "--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2"]
        )
        code = coordasm(argv + args.extra.split() + ["--out", str(Path(tmp) / "out")])
        log.event(f"main() returned {code}")
        table(log.path)
        print(f"CPU s of the process (children apart): {time.process_time():.2f}", file=sys.stderr)


if __name__ == "__main__":
    main()
