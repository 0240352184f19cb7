"""Mesh inputs end to end: load (repair, simplify, deviation), design K = 3, export STEP + full-resolution STL.

    PYTHONPATH=. .venv/bin/python bench/bench_mesh.py [--runs 3]

Cases: the bundled bunny demo (3k triangles, `coordasm demo`), and spot.obj (tests/data/meshes) subdivided
twice (94k triangles, made here, never in a test).  Prints one row per case: median seconds of the whole
command and of its stages, and the full-resolution checks (volume error, overlap-free by construction,
STEP deviation).  Targets (issue 11): 100k triangles <= 15 s, demo <= 3 s.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _spot_100k(folder: Path) -> Path:
    import trimesh

    from core.io.mesh import read_mesh, repair_mesh, MeshReport

    v, f = read_mesh(str(ROOT / "tests" / "data" / "meshes" / "spot.obj"))
    v, f = repair_mesh(v * 100.0, f, MeshReport("spot", "mm", 100.0))  # spot is ~1 unit: make it ~100 mm
    for _ in range(2):
        v, f = trimesh.remesh.subdivide(v, f)
    path = folder / "spot_94k.stl"
    trimesh.Trimesh(v, f, process=False).export(str(path))
    return path


def _run(argv: list[str]) -> tuple[float, dict]:
    from core.cli import main

    out = Path(argv[argv.index("--out") + 1])
    t0 = time.perf_counter()
    rc = main(argv)
    wall = time.perf_counter() - t0
    if rc != 0:
        raise SystemExit(f"bench: {' '.join(argv)} exited {rc}")
    return wall, json.loads((out / "design.json").read_text())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default="", help="run only the cases whose name contains this text")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_mesh_"))
    big = _spot_100k(tmp)
    cases = {"bunny demo (3k)": ["demo", "--out"],
             "spot x16 (94k), K=3": ["design", str(big), "--parts", "3", "--formats", "stl", "--out"]}
    print("| case | triangles in | B-rep faces | median total s | load s | realize s | mesh cut s | "
          "volume rel. error | STEP deviation % |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, argv in cases.items():
        if args.only not in name:
            continue
        walls, rec = [], {}
        for k in range(args.runs):
            w, rec = _run(argv + [str(tmp / f"out_{len(walls)}_{k}")])
            walls.append(w)
        mesh = rec["inputs"]["shape_info"]["mesh"]
        mo = rec.get("mesh_outputs") or {}
        dev = mo.get("deviation")
        dev_pct = "-" if dev is None else f"{100 * dev['share']:.3f}"
        t = rec["timings"]
        print(f"| {name} | {mesh['faces_in']} | {mesh['faces_out']} | {statistics.median(walls):.1f} | "
              f"{t['load']:.1f} | {t['realize']:.1f} | {sum((mo.get('timings') or {}).values()):.1f} | "
              f"{mo.get('volume_rel_error', float('nan')):.1e} | "
              f"{dev_pct} |", flush=True)
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
