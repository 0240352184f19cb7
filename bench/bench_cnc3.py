"""Time of the cnc3 cuttability check (core.fabrication) per part of a few default-mode designs: median over
repeats of propose_setups and of check_part with those setups, with face and sample counts.

Run:  .venv/bin/python bench/bench_cnc3.py [--repeats 3] [--radius 3] [--only joint_corner3,sphere]
Times in seconds; R in mm.  The designs themselves are made once and not timed.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import core  # noqa: E402
from core.fabrication import check_part, propose_setups  # noqa: E402
from core.fabrication.part_geometry import part_geometry  # noqa: E402
from core.shapes import builtin_directions, builtin_shape  # noqa: E402

CASES = {
    "joint_corner3": {"directions": builtin_directions("joint_corner3")},
    "sphere": {"preset": "tetra4"},
    "bowl": {"preset": "tetra4"},
}


def _median_time(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--radius", type=float, default=3.0, help="tool radius R, mm")
    ap.add_argument("--only", default="", help="comma list of shapes: " + ",".join(CASES))
    a = ap.parse_args(argv)
    names = [n for n in CASES if not a.only or n in a.only.split(",")]
    print(
        f"{'shape':<14} {'part':>4} {'faces':>5} {'cut':>4} {'samples':>7} {'setups':>6} "
        f"{'propose s':>9} {'check s':>8} {'ok':>3} {'corners':>7} {'slots':>5} {'teeth':>5}"
    )
    for name in names:
        shape = builtin_shape(name)
        result = core.design(name, **CASES[name])
        for k, part in enumerate(result.parts):
            geo = part_geometry(part, shape, a.radius)
            t_prop, setups = _median_time(lambda: propose_setups(part, shape, a.radius), a.repeats)
            setups = setups or [[0.0, 0.0, 1.0]]
            t_check, res = _median_time(lambda: check_part(part, shape, setups, a.radius), a.repeats)
            print(
                f"{name:<14} {k + 1:>4} {len(geo.faces):>5} {sum(g.is_cut for g in geo.faces):>4} "
                f"{sum(len(g.samples.points) for g in geo.faces):>7} {len(setups):>6} {t_prop:>9.2f} "
                f"{t_check:>8.2f} {'yes' if res.ok else 'no':>3} {len(res.sharp_corners):>7} "
                f"{len(res.narrow_slots):>5} {len(res.thin_teeth):>5}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
