"""Benchmark: contact-detection time against face count (not a test).

Grids of g x g x g touching unit cubes (6 planar faces each, 3 g^2 (g - 1) face-to-face
contacts), and the same grid with every second cube carrying a round through-hole (curved faces
that touch nothing, and holed planar faces).  Prints the median of 3 runs per size, split into
the stages of `detect_contacts` (face table, plane matching, overlaps, curved check).

    .venv/bin/python bench/bench_contacts.py [--sizes 3 6 9 12] [--runs 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import build123d as bd  # noqa: E402

from core.contacts.planar import detect_contacts  # noqa: E402


def grid(g: int, holes: bool, size: float = 10.0) -> list[bd.Solid]:
    cube = bd.Solid.make_box(size, size, size)
    holed = cube - bd.Solid.make_cylinder(0.25 * size, size, bd.Plane(origin=(0.5 * size, 0.5 * size, 0)))
    out = []
    for i in range(g):
        for j in range(g):
            for k in range(g):
                base = holed if holes and (i + j + k) % 2 == 0 else cube
                out.append(base.moved(bd.Location((i * size, j * size, k * size))))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 6, 9, 12])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    print(
        f"{'grid':>10} {'parts':>6} {'faces':>6} {'regions':>7} {'points':>7} "
        f"{'faces_s':>8} {'match_s':>8} {'overlap_s':>9} {'curved_s':>8} {'total_s':>8}"
    )
    for holes in (False, True):
        for g in args.sizes:
            solids = grid(g, holes)
            runs = []
            for _ in range(args.runs):
                t0 = time.perf_counter()
                det = detect_contacts(solids)
                runs.append((time.perf_counter() - t0, det))
            total, det = sorted(runs, key=lambda r: r[0])[len(runs) // 2]
            med = {k: statistics.median(r[1].timings[k] for r in runs) for k in ("faces", "match", "overlap", "curved")}
            expect = 3 * g * g * (g - 1)
            assert len(det.regions) == expect, (len(det.regions), expect)
            label = f"{g}^3{'+holes' if holes else ''}"
            print(
                f"{label:>10} {len(solids):6d} {det.n_faces:6d} {len(det.regions):7d} {len(det.contacts):7d} "
                f"{med['faces']:8.3f} {med['match']:8.3f} {med['overlap']:9.3f} {med['curved']:8.3f} {total:8.3f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
