"""End-to-end time of the two cases the thin-material pre-screen is for, before and after, in one run:
`coordasm demo` (the bundled bunny) and `coordasm design joint_post2 --process cnc3 --tool-radius 3
--clearance 0.2` (the held post).  Each run is a fresh process (imports included, as a user waits for them).

    .venv/bin/python bench/bench_slivers.py [--repeats 3] [--baseline main] [--cases demo,post2]

--baseline REV exports that git revision (git archive, no worktree) into a temporary folder and runs it the
same way, interleaved with this checkout's runs, so both see the same machine load.  Printed per checkout
and case: the verdict, the median wall and CPU (user + sys of the child process) seconds over the repeats,
the pipeline's own stage split (medians, from the --json summary: load, init, kinematic, realize, verify,
stability) and what happened to each candidate (v: valid, P: refused by the pre-screen, R: refused by the
realization).  On a busy machine wall times include waiting; CPU times are the better comparison.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "demo": ["demo"],
    "post2": ["design", "joint_post2", "--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2"],
}
STAGES = ("load", "init", "kinematic", "realize", "verify", "stability")


def run_once(checkout: Path, case: str, out: Path) -> dict:
    """One CLI run in a fresh interpreter: wall and CPU seconds, the --json summary, candidate outcomes."""
    argv = CASES[case] + ["--out", str(out), "--json"]
    env = dict(os.environ, PYTHONPATH=str(checkout), PYTHONDONTWRITEBYTECODE="1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from core.cli import main; sys.exit(main())", *argv],
        cwd=checkout,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    try:
        summary = json.loads(proc.stdout)
    except json.JSONDecodeError:
        raise RuntimeError(
            f"{case} in {checkout}: no JSON summary (exit {proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}"
        ) from None
    tried = []
    design_json = out / "design.json"
    if summary.get("valid") and design_json.is_file():
        tried = json.loads(design_json.read_text()).get("candidates_tried", [])
    else:
        # "none of N candidate(s) gave valid parts: seed S #R: <result> (<reason>); seed ..."
        tried = [
            {"result": r.split(" (")[0], "reason": r}
            for r in re.split(r"(?:: |; )seed \d+ #\d+: ", summary.get("reason", ""))[1:]
        ]
    code = "".join(
        "v" if t["result"] == "valid" else "P" if "predicted on a mesh split" in t["reason"] else "R" for t in tried
    )
    return {
        "wall": wall,
        "cpu": cpu,
        "valid": bool(summary.get("valid")),
        "timings": summary.get("timings") or {},
        "candidates": code,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="a git revision to compare with (e.g. main)")
    ap.add_argument("--cases", default="demo,post2")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    cases = [c for c in a.cases.split(",") if c]
    with tempfile.TemporaryDirectory(prefix="bench-slivers-") as tmp:
        checkouts = {"this": ROOT}
        if a.baseline:
            base = Path(tmp) / "baseline"
            base.mkdir()
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", a.baseline], check=True, capture_output=True)
            subprocess.run(["tar", "-x", "-C", str(base)], input=archive.stdout, check=True)
            checkouts = {a.baseline: base, "this": ROOT}
        runs: dict[tuple[str, str], list[dict]] = {(n, c): [] for n in checkouts for c in cases}
        for r in range(a.repeats):
            for case in cases:
                for name, path in checkouts.items():  # interleaved: both see the same load
                    runs[(name, case)].append(run_once(path, case, Path(tmp) / f"out-{name}-{case}-{r}"))
    rows = []
    for (name, case), rs in runs.items():
        med = {s: statistics.median(x["timings"].get(s, 0.0) for x in rs) for s in STAGES}
        rows.append(
            {
                "checkout": name,
                "case": case,
                "valid": [x["valid"] for x in rs],
                "wall_median_s": statistics.median(x["wall"] for x in rs),
                "cpu_median_s": statistics.median(x["cpu"] for x in rs),
                "wall_runs_s": [x["wall"] for x in rs],
                "cpu_runs_s": [x["cpu"] for x in rs],
                "stages_median_s": med,
                "candidates": [x["candidates"] for x in rs],
            }
        )
    if a.json:
        print(json.dumps(rows, indent=2))
        return 0
    head = f"{'checkout':>10} {'case':>6} {'valid':>6} {'wall':>7} {'cpu':>7} " + " ".join(
        f"{s[:8]:>8}" for s in STAGES
    )
    print(f"median of {a.repeats} runs, seconds; stage split from the pipeline's own timings (wall)")
    print(head + "  candidates")
    for row in rows:
        st = " ".join(f"{row['stages_median_s'][s]:8.2f}" for s in STAGES)
        print(
            f"{row['checkout']:>10} {row['case']:>6} {str(all(row['valid'])):>6} {row['wall_median_s']:7.2f} "
            f"{row['cpu_median_s']:7.2f} {st}  {','.join(row['candidates'])}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
