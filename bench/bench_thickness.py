"""Cost of the thin-material rule (core.fabrication.thickness) per design: median over repeats.

For each case the kinematic stage (seed 0) and one realization (allow_thin, no repairs) give the
final parts; then thin_material is timed on them with the realization's part meshes (as realize
calls it) and the input's measure both fresh (first candidate of a design) and cached (later ones).
Run:  .venv/bin/python bench/bench_thickness.py [--repeats 5] [--only sphere-6,torus-4]
Times in seconds, shares in percent of the area.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.bench_realize import model_for, shape_and_directions  # noqa: E402
from core.fabrication import thickness  # noqa: E402
from core.realize import realize  # noqa: E402
from core.geometry.tessellation import part_meshes  # noqa: E402

CASES = [("sphere", 6), ("torus", 4), ("bowl", 4), ("mug", 4), ("bunny", 3)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--only", default="", help="comma list like sphere-6,bunny-3")
    ap.add_argument("--samples", type=int, default=thickness.DEFAULT_SAMPLES)
    a = ap.parse_args(argv)
    only = {(s.split("-")[0], int(s.split("-")[1])) for s in a.only.split(",") if s}
    print(
        f"{'shape':7s} {'K':>2s} {'tris':>7s} {'fresh s':>8s} {'cached s':>8s} {'input %':>8s} "
        f"{'worst part %':>28s} {'ok':>5s}"
    )
    for name, k in CASES:
        if only and (name, k) not in only:
            continue
        if name == "mug":
            from core.shapes import builtin_shape

            shape, dirs = builtin_shape("mug"), k
        else:
            shape, dirs = shape_and_directions(name, k)
        real = realize(shape, model_for(shape, dirs, False), allow_thin=True, thin_repairs=0, motion_check=False)
        meshes = part_meshes(real.parts)
        tau = real.checks["thickness"]["tau"]
        fresh, cached = [], []
        for _ in range(a.repeats):
            thickness._INPUT_CACHE.clear()
            t0 = time.perf_counter()
            thickness.thin_material(real.parts, shape, tau, samples=a.samples, meshes=meshes)
            fresh.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            thickness.thin_material(real.parts, shape, tau, samples=a.samples, meshes=meshes)
            cached.append(time.perf_counter() - t0)
        # the shares as realize judged them (with its cut-face flags: inherited thinness credited)
        th = real.checks["thickness"]
        worst = max(th["parts"], key=lambda p: p["excess"])
        print(
            f"{name:7s} {k:2d} {sum(len(m.triangles) for m in meshes):7d} {statistics.median(fresh):8.3f} "
            f"{statistics.median(cached):8.3f} {100 * th['input_share']:8.2f} "
            f"{100 * worst['share']:8.2f} (p{worst['part']}, inherited {100 * worst['inherited']:.2f}) "
            f"{str(th['ok']):>5s}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
