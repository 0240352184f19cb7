"""The import floor of every `coordasm` process: `import core, build123d` in a fresh interpreter, on this
checkout and optionally on a baseline checkout in the same run (the runs alternate, so both see the same load).

Per checkout: medians over --runs of the child's CPU seconds (user + system) and wall seconds, and which of
the packages build123d loads eagerly but a design never uses (core/deferred_imports.py) are in sys.modules.
Run:  .venv/bin/python bench/bench_import_floor.py [--runs 5] [--baseline-dir DIR]
(DIR: another checkout, e.g. `git archive main | tar -x -C /tmp/main`; it runs with this venv.)
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
UNUSED = ["sklearn", "scipy.stats", "ezdxf", "svgpathtools", "requests", "threejs_materials", "IPython", "ssl"]
# the child reports its own CPU (the interpreter's start and the imports) and what it loaded
CHILD = f"""
import json, resource, sys
import core, build123d
ru = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps([ru.ru_utime + ru.ru_stime, [m for m in {UNUSED!r} if m in sys.modules]]))
"""


def run_once(root: Path) -> tuple[float, float, list[str]]:
    """(CPU s, wall s, unused packages loaded) of one fresh `import core, build123d` with root's code."""
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", CHILD],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())},
        capture_output=True,
        text=True,
        check=True,
    )
    wall = time.perf_counter() - t0
    cpu, loaded = json.loads(out.stdout)
    return cpu, wall, loaded


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--baseline-dir", type=Path, default=None, help="another checkout, timed in the same run")
    args = ap.parse_args(argv)
    roots = {"this": ROOT} | ({"base": args.baseline_dir.resolve()} if args.baseline_dir else {})
    samples: dict[str, list[tuple[float, float, list[str]]]] = {k: [] for k in roots}
    for _ in range(args.runs):
        for k, root in roots.items():  # alternate the checkouts: both see the same load
            samples[k].append(run_once(root))
    print(f"import core, build123d: medians of {args.runs} fresh processes, seconds (CPU: user + system)")
    print(f"{'checkout':9s} {'cpu':>6s} {'wall':>6s}  unused packages loaded")
    for k, runs in samples.items():
        cpu, wall = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
        print(f"{k:9s} {cpu:6.2f} {wall:6.2f}  {', '.join(runs[0][2]) or '-'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
