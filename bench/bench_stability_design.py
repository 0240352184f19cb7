"""End-to-end time of `coordasm demo` and `coordasm design sphere --parts 6`, and of their stability stage.

    .venv/bin/python bench/bench_stability_design.py [--runs 3] [--tree DIR ...]

Each --tree is a source checkout (default: this one) run as `python -c 'core.cli.main()'` with that tree
first on PYTHONPATH, so a before / after pair is timed in one session, runs interleaved.  Prints per tree and
case the median wall time of the command and the median of design.json's timings["stability"] (s), and
whether the designs agree across trees (interface planes and part volumes, to 1e-6 relative).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
CASES = {"demo": ["demo"], "sphere K=6": ["design", "sphere", "--parts", "6"]}
MAIN = "import sys; from core.cli import main; sys.exit(main())"


def run(tree: Path, args: list[str], out: Path) -> tuple[float, dict]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", MAIN, *args, "--out", str(out), "--json"],
        cwd=tree,
        env=env,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "design.json").read_text())


def fingerprint(rec: dict) -> tuple:
    vols = tuple(round(p["volume"], 6) for p in rec["parts"])
    return vols, json.dumps(rec["interface"], sort_keys=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--tree", action="append", type=Path)
    ap.add_argument("--case", action="append", choices=list(CASES))
    a = ap.parse_args()
    trees = a.tree or [HERE]
    cases = a.case or list(CASES)
    walls: dict = {}
    stab: dict = {}
    prints: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.runs):
            for case in cases:
                for t, tree in enumerate(trees):
                    out = Path(tmp) / f"{t}-{case.replace(' ', '_').replace('=', '')}-{r}"
                    wall, rec = run(tree, CASES[case], out)
                    walls.setdefault((t, case), []).append(wall)
                    stab.setdefault((t, case), []).append(rec["timings"]["stability"])
                    prints.setdefault(case, set()).add(fingerprint(rec))
    print(f"{'tree':<40} {'case':<12} {'wall s':>8} {'stability s':>12}   (medians of {a.runs})")
    for (t, case), w in walls.items():
        print(f"{str(trees[t]):<40} {case:<12} {statistics.median(w):8.2f} {statistics.median(stab[(t, case)]):12.2f}")
    for case, fp in prints.items():
        print(
            f"{case}: {'identical designs' if len(fp) == 1 else f'{len(fp)} DIFFERENT designs'} across runs and trees"
        )


if __name__ == "__main__":
    main()
