"""CPU of the work the thin-aware centre search and the realization's thin pre-screen share (issue #10 item 6).

Before the kinematic stage, core.kinematic_design.thin_aware checks the bare cone faces around the sphere
rule's centre on a mesh split of the input; then the kinematic stage and every realization's pre-screen
(core.realize.thin_prescreen) redo parts of that work.  They now share: one ShapeProbe per design, the rule's
sphere of that probe (core.model.sphere), the neighbouring pairs of the directions (core.model.cones), the
input's manifold and the cone regions of the mesh split (core.realize.thin_prescreen).

Per case, REPEATS fresh interpreters each run the kinematic stage (`core.design(..., stage="kinematic")`, which
includes the centre search) and then realize its first candidate (`core.realize`, which includes the
pre-screen; the bunny's first candidate is refused by it, as in the pipeline, which goes on to the next), timing each with process_time (CPU seconds: steadier than wall time on a shared machine).
The table gives medians.  Run it on two checkouts to compare:

    .venv/bin/python bench/bench_thin_share.py [--only sphere6 bunny] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 3
CASES = {"sphere6": "sphere K=6 (octa6)", "bunny": "bunny demo K=3"}

CHILD = """
import json, sys, time
import core
from core.realize import RealizationError, realize
key = sys.argv[1]
if key == "bunny":
    from core.cli.demo_cmd import BUNNY, BUNNY_DIRECTIONS
    args, kw = (str(BUNNY),), {"directions": BUNNY_DIRECTIONS}
else:
    from core.shapes import sphere
    args, kw = (sphere(),), {"preset": "octa6"}
c0 = time.process_time()
res = core.design(*args, **kw, stage="kinematic")
c1 = time.process_time()
try:
    realize(res.shape, res.kinematic.model, input_checked=True)
    refused = False
except RealizationError:  # the bunny's first candidate: its pre-screen refuses it before any B-rep boolean
    refused = True
c2 = time.process_time()
centre = res.record.get("centre_search") or {}
print(json.dumps({"kinematic": c1 - c0, "realize": c2 - c1, "refused": refused, "centre_wall": centre.get("seconds")}))
"""


def run_case(key: str) -> dict:
    """One fresh interpreter: CPU seconds of the kinematic stage and of one realization."""
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, key],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())},
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"{key}: the child failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=sorted(CASES), help="cases to run")
    ap.add_argument("--repeats", type=int, default=REPEATS, help=f"fresh runs per case (default {REPEATS})")
    args = ap.parse_args(argv)
    print(f"checkout: {ROOT}")
    print("| case | kinematic stage CPU (s) | one realization CPU (s) | sum | runs |")
    print("|---|---|---|---|---|")
    for key in args.only or list(CASES):
        runs = [run_case(key) for _ in range(args.repeats)]
        kin = statistics.median(r["kinematic"] for r in runs)
        real = statistics.median(r["realize"] for r in runs)
        both = statistics.median(r["kinematic"] + r["realize"] for r in runs)
        note = " (refused by its pre-screen)" if runs[0]["refused"] else ""
        print(f"| {CASES[key]} | {kin:.2f} | {real:.2f}{note} | {both:.2f} | {len(runs)} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
