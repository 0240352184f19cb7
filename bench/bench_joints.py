"""Gallery joints from members: joint time, full design time (median), validity, and how well part i
follows member i (share of member i's volume inside part i; 1.0 = the part is the member).

Run:  .venv/bin/python bench/bench_joints.py [--repeats 1] [--only joint_l,joint_t]
Default mode (no cnc3 process).  Times in seconds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import core  # noqa: E402
from core.joints import joint_from_members  # noqa: E402
from core.joints.gallery import GALLERY  # noqa: E402
from core.pipeline import DesignFailed  # noqa: E402


def follows(parts, members) -> list[float]:
    """Per member: volume of (part i & member i) / volume of member i."""
    out = []
    for p, m in zip(parts, members):
        common = p & m.solid
        v = 0.0 if common is None else sum(s.volume for s in common.solids())
        out.append(v / m.solid.volume)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--only", default="", help="comma-separated gallery names")
    args = ap.parse_args(argv)
    names = [n for n in args.only.split(",") if n] or list(GALLERY)
    print(f"{'joint':15s} {'K':>2s} {'joint s':>8s} {'design s':>9s} {'valid':>6s}  part i follows member i")
    for name in names:
        t_joint, t_design = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            joint_from_members(GALLERY[name]())
            t_joint.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            try:
                result = core.design(GALLERY[name]())
                valid = result.valid
            except DesignFailed as exc:  # reported as a row, not hidden
                result, valid = exc.result, False
            t_design.append(time.perf_counter() - t0)
        share = follows(result.parts, GALLERY[name]()) if valid else []
        print(
            f"{name:15s} {len(GALLERY[name]()):2d} {statistics.median(t_joint):8.2f} "
            f"{statistics.median(t_design):9.2f} {str(valid):>6s}  {' '.join(f'{s:.2f}' for s in share)}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
