"""Where a held node's design goes: CPU seconds per stage of `core.design` on a gallery joint of the held-node
or board-joint route (core/joints/held_design.py), default process against cnc3, medians of --runs designs in
this process.

Stages: the clearance build and the nominal build of the partition (core.joints.held_node), the part meshes,
the two tilings, the finite motion, the thin rule, the two verifications, the measured gaps, the cnc3
verdict (cnc3 only; the checker itself runs in a forked child) and the stability section; "other" is the rest of core.design (joint from members,
records).  A warm-up design runs first, so lazy imports are not charged to a stage.  CPU is the steady
number on a shared machine; read the two columns of one run against each other (issue 10 item 6: cnc3 <=
3x default; docs/design.md section 17.6).
Run:  .venv/bin/python bench/bench_held_stages.py [--runs 3] [--only joint_post4_two_heights,joint_post4_held]
      [--tool-radius 3] [--clearance 0.2]
"""

from __future__ import annotations

import argparse
import functools
import importlib
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOINTS = ["joint_post4_two_heights", "joint_post4_held", "joint_post2"]
# (module, function, stage) of a held node's or board joint's design, the one list of them: bench_critical_path
# imports it and adds its own (the checker's check_assembly, which runs inside "cnc3 verdict" when it runs in
# this process: summed here it would count twice).  held_design imports the first two at module level, the
# rest inside its function.
STAGES = [
    ("core.joints.held_design", "held_node_parts", "build"),
    ("core.joints.held_design", "board_joint_parts", "build"),  # joint_cabinet: one build, its exact parts nominal
    ("core.joints.held_design", "machine_held", "cnc3 verdict"),
    ("core.geometry.tessellation", "part_meshes", "part meshes"),
    ("core.realize.tiling", "tiling_check", "tiling"),
    ("core.realize.motion_check", "finite_motion", "finite motion"),
    ("core.joints.held_design", "_thin", "thin rule"),
    ("core", "verify", "verify"),
    ("core.joints.held_clearance", "clearance_check", "measured gaps"),
    ("core.joints.held_design", "_stability", "stability"),
]


class StageClock:
    """CPU seconds per stage name, charged by wrappers installed around the stage functions."""

    FIRST_THEN_NOMINAL = {
        "build": ("build, C", "build, nominal"),
        "tiling": ("tiling, final", "tiling, nominal"),
        "verify": ("verify, final", "verify, nominal"),
    }

    def __init__(self) -> None:
        self.spent: dict[str, float] = {}

    def install(self) -> None:
        for module, name, stage in STAGES:
            mod = importlib.import_module(module)
            setattr(mod, name, self._timed(getattr(mod, name), stage))

    def _timed(self, fn, stage: str):
        @functools.wraps(fn)
        def run(*args, **kwargs):
            key = stage
            if stage in self.FIRST_THEN_NOMINAL:  # the final parts (clearance build) first, then the nominal
                first, nominal = self.FIRST_THEN_NOMINAL[stage]
                key = nominal if first in self.spent else first
            c0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.spent[key] = self.spent.get(key, 0.0) + time.process_time() - c0

        return run


def design_stages(clock: StageClock, joint: str, options: dict) -> dict[str, float]:
    """One core.design of the gallery joint: CPU s per stage, "other" and "total"."""
    import core
    from core.joints.gallery import GALLERY

    clock.spent = {}
    c0 = time.process_time()
    core.design(GALLERY[joint](), **options)
    total = time.process_time() - c0
    out = dict(clock.spent)
    out["other"] = total - sum(out.values())
    out["total"] = total
    return out


def medians(runs: list[dict[str, float]]) -> dict[str, float]:
    keys = {k for r in runs for k in r}
    return {k: statistics.median(r.get(k, 0.0) for r in runs) for k in keys}


def print_table(joint: str, base: dict[str, float], cnc: dict[str, float], runs: int) -> None:
    print(f"\n{joint}: CPU s per stage, medians of {runs} design(s)")
    print(f"{'stage':18s} {'default':>8s} {'cnc3':>8s} {'cnc3 - default':>14s}")
    builds = [s for s in ("build, C", "build, nominal") if s in cnc]
    order = builds + sorted(k for k in cnc.keys() | base.keys() if k not in (*builds, "other", "total"))
    for k in order + ["other", "total"]:
        b, c = base.get(k, 0.0), cnc.get(k, 0.0)
        print(f"{k:18s} {b:8.2f} {c:8.2f} {c - b:14.2f}")
    print(f"{'cnc3 / default':18s} {cnc['total'] / base['total']:17.2f}  (target <= 3)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default=",".join(JOINTS), help="comma list of gallery joints (held-node route)")
    ap.add_argument("--tool-radius", type=float, default=3.0)
    ap.add_argument("--clearance", type=float, default=0.2)
    a = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))  # here, not on import: bench_critical_path imports STAGES and times PYTHONPATH's
    clock = StageClock()
    clock.install()
    default = {"clearance": a.clearance}
    cnc3 = default | {"process": "cnc3", "tool_radius": a.tool_radius}
    for joint in [j for j in a.only.split(",") if j]:
        design_stages(clock, joint, cnc3)  # warm-up: lazy imports, first-call caches
        base, cnc = [], []
        for _ in range(a.runs):  # alternated: both processes see the same load
            base.append(design_stages(clock, joint, default))
            cnc.append(design_stages(clock, joint, cnc3))
        print_table(joint, medians(base), medians(cnc), a.runs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
