"""The whole stability stage of real designs, as `design` runs it, in two source trees: time and every number.

    .venv/bin/python bench/bench_stability_real.py [--runs 5] [--tree DIR ...] [--parts DIR] [--case NAME ...]

Cases: the bunny demo's 3 parts (up +y), core.design("sphere", parts=6) and parts=15 (up +z), clearance 0.
The parts are designed once with this tree's core and written as BREP into --parts (kept there and reused
when it is given).  Each --tree (default: this one; give the old tree first as the baseline, e.g. an export
of main) runs in its own subprocess: it verifies the parts (the design's final verification, whose contact
detection the stability stage reuses) and then times `design_stability` --runs times, wall and CPU
(process time) per run.  Prints per case and tree the first run (cold: as in a design, the floor clouds are
tessellated then), the medians (total and per stage, s) and how many numbers of the stability section differ
from the first tree's beyond 1e-6 relative, naming them.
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
CASES = {
    "bunny demo": ("bunny", 3, (0.0, 1.0, 0.0)),
    "sphere K=6": ("sphere", 6, (0.0, 0.0, 1.0)),
    "sphere K=15": ("sphere", 15, (0.0, 0.0, 1.0)),
}
STAGES = ("setup", "motion", "frictionless", "friction", "tilt", "play")
RTOL = 1e-6


def design_parts(case: str, folder: Path) -> None:
    """Design the case with this tree and write part_k.brep and meta.json into folder."""
    sys.path.insert(0, str(HERE))
    import core
    from OCP.BRepTools import BRepTools

    shape, k, up = CASES[case]
    if shape == "bunny":
        from core.cli.demo_cmd import BUNNY, BUNNY_DIRECTIONS

        result = core.design(str(BUNNY), directions=BUNNY_DIRECTIONS)
    else:
        result = core.design(shape, parts=k)
    folder.mkdir(parents=True, exist_ok=True)
    for n, part in enumerate(result.parts):
        BRepTools.Write_s(part.wrapped, str(folder / f"part_{n}.brep"))
    (folder / "meta.json").write_text(
        json.dumps({"n": len(result.parts), "up": up, "directions": [[float(x) for x in d] for d in result.directions]})
    )


def worker(folder: Path, runs: int) -> None:
    """(in a tree's subprocess) verify the parts, then time design_stability; JSON on stdout."""
    import numpy as np

    from core.io.parts import load_parts
    from core.physics.design_section import design_stability
    from core.verifier import verify

    meta = json.loads((folder / "meta.json").read_text())
    parts = [p.solid for p in load_parts([str(folder / f"part_{n}.brep") for n in range(meta["n"])])]
    d = np.array(meta["directions"])
    detection = verify(parts, directions=d, gap=0.0).detection
    walls, cpus, stages, section = [], [], [], None
    for _ in range(runs):
        w, c = time.perf_counter(), time.process_time()
        report, support = design_stability(parts, d, meta["up"], 0.4, 0.0, contacts=detection)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
        stages.append(report.timings)
        section = {"support": support, **report.to_dict()}
        section.pop("timings")
    print(json.dumps({"wall": walls, "cpu": cpus, "stages": stages, "section": section}))


def flatten(value, key: str = "") -> dict:
    if isinstance(value, dict):
        return {k2: v2 for k, v in value.items() for k2, v2 in flatten(v, f"{key}.{k}" if key else k).items()}
    if isinstance(value, list):
        return {k2: v2 for i, v in enumerate(value) for k2, v2 in flatten(v, f"{key}[{i}]").items()}
    return {key: value}


def differences(a: dict, b: dict) -> list[str]:
    """Keys of the flattened sections whose values differ (numbers beyond RTOL relative, 1e-9 absolute)."""
    fa, fb = flatten(a), flatten(b)
    out = []
    for k in sorted(set(fa) | set(fb)):
        x, y = fa.get(k, "<missing>"), fb.get(k, "<missing>")
        num = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y))
        if (num and abs(x - y) > 1e-9 + RTOL * max(abs(x), abs(y))) or (not num and x != y):
            out.append(f"{k}: {x} -> {y}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--tree", action="append", type=Path)
    ap.add_argument("--parts", type=Path, help="folder of designed parts (made when missing, then reused)")
    ap.add_argument("--case", action="append", choices=list(CASES))
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return worker(a.worker, a.runs)
    trees = [t.resolve() for t in (a.tree or [HERE])]
    cases = a.case or list(CASES)
    with tempfile.TemporaryDirectory() as tmp:
        root = a.parts or Path(tmp)
        results = {}
        for case in cases:
            folder = root / case.replace(" ", "_").replace("=", "")
            if not (folder / "meta.json").is_file():
                print(f"designing {case} ...", file=sys.stderr, flush=True)
                design_parts(case, folder)
            for tree in trees:
                env = {**os.environ, "PYTHONPATH": str(tree)}
                out = subprocess.run(
                    [sys.executable, str(Path(__file__).resolve()), "--worker", str(folder), "--runs", str(a.runs)],
                    cwd=tree,
                    env=env,
                    check=True,
                    capture_output=True,
                    text=True,
                )
                results[(case, tree)] = json.loads(out.stdout.strip().splitlines()[-1])
    med = statistics.median
    print(f"medians of {a.runs} runs (s); CPU = process time; the first tree is the baseline for 'differ'")
    print(
        f"{'case':<12} {'tree':<28} {'contacts':>8} {'1st wall':>8} {'1st CPU':>7} {'wall':>6} {'CPU':>6} "
        + " ".join(f"{s:>8}" for s in STAGES)
        + f" {'mu*':>7} {'differ':>6}"
    )
    for case in cases:
        base = results[(case, trees[0])]["section"]
        for tree in trees:
            r = results[(case, tree)]
            diff = differences(base, r["section"])
            mu = r["section"]["min_friction"]
            print(
                f"{case:<12} {str(tree)[-28:]:<28} {r['section']['n_contacts']:>8} {r['wall'][0]:8.3f} "
                f"{r['cpu'][0]:7.3f} {med(r['wall']):6.3f} "
                f"{med(r['cpu']):6.3f} "
                + " ".join(f"{med(t[s] for t in r['stages']):8.3f}" for s in STAGES)
                + f" {'none' if mu is None else f'{mu:.4f}':>7} {len(diff):>6}"
            )
            for line in diff:
                print(f"    differs: {line}")


if __name__ == "__main__":
    main()
