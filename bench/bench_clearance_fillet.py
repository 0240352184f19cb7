"""Clearance with rounds against the plain design (issue 10 item 6): `design sphere --parts 6` plain, with
`--clearance 0.2`, and with `--clearance 0.2 --fillet 1`, on this checkout and (--base DIR) on another one.

Each run is a fresh interpreter on one checkout's code (imports before the clock); runs are interleaved
(run r of every case on every checkout before run r + 1), so a change in the machine's load hits all of
them alike.  Per case and checkout: medians over --runs of the wall time and of the CPU time (the process
plus its fillet children), the ratios to the same checkout's plain design, the verification and stability
stage times (wall), and the fillet outcome of the last run (edges rounded / edges left after a CPU limit
or an OCCT failure; the limits are CPU time since docs/design.md 17.3, before that a loaded machine rounded fewer).

Run:  .venv/bin/python bench/bench_clearance_fillet.py [--runs 3] [--base /path/to/other/checkout]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "plain": {},
    "--clearance 0.2": {"clearance": 0.2},
    "--clearance 0.2 --fillet 1": {"clearance": 0.2, "fillet": 1.0},
}
CHILD = """
import json, resource, sys, time
import build123d, core
def cpu():
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime
w0, c0 = time.perf_counter(), cpu()
r = core.design("sphere", parts=6, **json.loads(sys.argv[1]))
out = {"wall": time.perf_counter() - w0, "cpu": cpu() - c0, "verify": r.record["timings"]["verify"],
       "stability": r.record["timings"]["stability"], "fillet": None}
f = r.record["realization"]["checks"].get("fillet")
if f:
    out["fillet"] = [f["filleted_edges"], f["skipped_edges"]]
print(json.dumps(out))
"""


def one_run(root: Path, opts: dict) -> dict:
    """core.design in a fresh interpreter on the checkout `root`; its timings (s) and fillet outcome."""
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, json.dumps(opts)],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())},
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"design {opts} on {root} failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--base", type=Path, default=None, help="another checkout to measure alongside (e.g. main)")
    a = ap.parse_args(argv)
    roots = {"base": a.base.resolve(), "this": ROOT} if a.base else {"this": ROOT}
    rows: dict[tuple[str, str], list[dict]] = {(c, k): [] for c in CASES for k in roots}
    for r in range(a.runs):
        for case, opts in CASES.items():
            for key, root in roots.items():
                rows[(case, key)].append(one_run(root, opts))
                print(f"run {r + 1}/{a.runs} {case} on {key}: {rows[(case, key)][-1]}", file=sys.stderr, flush=True)
    print(f"\nsphere, 6 parts; medians of {a.runs} runs, seconds (cpu: the process and its fillet children)")
    print(
        f"{'case':28s} {'code':5s} {'wall':>7s} {'cpu':>7s} {'x plain wall':>12s} {'x plain cpu':>11s} "
        f"{'verify':>7s} {'stability':>9s} {'fillet edges ok/left':>20s}"
    )
    for key in roots:
        plain = [statistics.median(x[m] for x in rows[("plain", key)]) for m in ("wall", "cpu")]
        for case in CASES:
            runs = rows[(case, key)]
            wall, cpu, ver, stab = (
                statistics.median(x[m] for x in runs) for m in ("wall", "cpu", "verify", "stability")
            )
            fil = runs[-1]["fillet"]
            print(
                f"{case:28s} {key:5s} {wall:7.2f} {cpu:7.2f} {wall / plain[0]:12.2f} {cpu / plain[1]:11.2f} "
                f"{ver:7.2f} {stab:9.2f} {'-' if fil is None else f'{fil[0]}/{fil[1]}':>20s}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
