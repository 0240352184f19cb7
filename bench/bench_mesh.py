"""Mesh inputs end to end: load (repair, simplify, deviation), design K = 3, export STEP + full-resolution STL.

    PYTHONPATH=. .venv/bin/python bench/bench_mesh.py [--runs 3] [--only TEXT] [--big]

Cases: the bundled bunny demo (3k triangles, `coordasm demo`), spot.obj (tests/data/meshes, scaled to
~170 mm) subdivided twice (94k triangles) and, with --big, four times (1.5M), and the bumpy blob of the tests
at 82k triangles, made here, never in a test.  spot's K = 3 candidates all break the thin-material rule (a
realization matter), so the spot cases run with --allow-thin, and at 94k its full-resolution part 2 is
pinched, so that design is refused (a row saying so); the blob designs validly.  Prints one row per case: median wall seconds
of the whole command and of its stages (load = read + repair + crossing test + simplify + slivers +
B-rep conversion; design = kinematic + realize + verify + stability; mesh cut = the full-resolution parts;
export = writing the files), the process CPU seconds (this process and its children: on a loaded machine
wall time is noise), and the full-resolution checks.  Targets (issue 11): 100k triangles <= 15 s, demo <= 3 s.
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


def _spot(folder: Path, times: int) -> Path:
    """spot.obj scaled to ~170 mm and subdivided `times` times (5,856 * 4**times triangles), as STL."""
    import trimesh

    from core.io.mesh import read_mesh, repair_mesh, MeshReport

    v, f = read_mesh(str(ROOT / "tests" / "data" / "meshes" / "spot.obj"))
    v, f = repair_mesh(v * 100.0, f, MeshReport("spot", "mm", 100.0))  # spot is ~1 unit: make it ~100 mm
    for _ in range(times):
        v, f = trimesh.remesh.subdivide(v, f)
    path = folder / f"spot_{len(f) // 1000}k.stl"
    trimesh.Trimesh(v, f, process=False).export(str(path))
    return path


def _blob(folder: Path, subdiv: int) -> Path:
    """The bumpy blob of tests/test_mesh_full.py (icosphere, radius ~30 mm), 20 * 4**subdiv triangles, as STL."""
    import trimesh

    m = trimesh.creation.icosphere(subdiv, radius=30.0)
    d = m.vertices / np.linalg.norm(m.vertices, axis=1)[:, None]
    r = 30.0 * (1 + 0.12 * np.sin(3 * d[:, 0]) * np.cos(2 * d[:, 1]) + 0.08 * d[:, 2] ** 2)
    path = folder / f"blob_{len(m.faces) // 1000}k.stl"
    trimesh.Trimesh(d * r[:, None], m.faces, process=False).export(str(path))
    return path


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    import resource

    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _run(argv: list[str]) -> tuple[float, float, dict]:
    from core.cli import main

    out = Path(argv[argv.index("--out") + 1])
    t0, c0 = time.perf_counter(), _cpu()
    rc = main(argv)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    if rc == 1:  # a refused design (e.g. a full-resolution part in pieces): its row says so
        return wall, cpu, {}
    if rc != 0:
        raise SystemExit(f"bench: {' '.join(argv)} exited {rc}")
    return wall, cpu, json.loads((out / "design.json").read_text())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default="", help="run only the cases whose name contains this text")
    ap.add_argument("--big", action="store_true", help="add the 1.5M-triangle case (minutes, ~4 GB)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_mesh_"))
    spot = ["--parts", "3", "--allow-thin", "--formats", "stl"]
    blob = ["--parts", "3", "--mesh-faces", "2000", "--seed", "1", "--formats", "stl"]  # valid without --allow-thin
    cases = {
        "bunny demo (3k)": lambda: ["demo", "--out"],
        "spot x16 (94k), K=3": lambda: ["design", str(_spot(tmp, 2)), *spot, "--out"],
        "blob (82k), K=3": lambda: ["design", str(_blob(tmp, 6)), *blob, "--out"],
    }
    if args.big:
        cases["spot x256 (1.5M), K=3"] = lambda: ["design", str(_spot(tmp, 4)), *spot, "--out"]
    print(
        "| case | triangles in | B-rep faces | total s | CPU s | load s | design s | mesh cut s | export s | "
        "volume rel. error | STEP deviation % |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, make in cases.items():
        if args.only not in name:
            continue
        argv = make()
        rows = []
        for k in range(args.runs):
            rows.append(_run(argv + [str(tmp / f"out_{len(name)}_{k}")]))
        rec = rows[-1][2]
        if not rec:
            walls, cpus = (statistics.median(r[k] for r in rows) for k in (0, 1))
            print(f"| {name} | refused (exit 1) | - | {walls:.1f} | {cpus:.1f} | - | - | - | - | - | - |", flush=True)
            continue
        mesh = rec["inputs"]["shape_info"]["mesh"]
        mo = rec.get("mesh_outputs") or {}
        dev = mo.get("deviation")
        dev_pct = "-" if dev is None else f"{100 * dev['share']:.3f}"

        def med(key):
            return statistics.median(r[2]["timings"].get(key, 0.0) for r in rows)

        design = sum(med(k) for k in ("init", "kinematic", "realize", "verify", "stability"))

        def cut_of(r):
            return sum((r[2].get("mesh_outputs") or {}).get("timings", {}).values())

        cut = statistics.median(cut_of(r) for r in rows)
        # design.json's total ends before the mesh cut; the rest of the command's wall time is writing files
        export = statistics.median(r[0] - r[2]["timings"]["total"] - cut_of(r) for r in rows)
        print(
            f"| {name} | {mesh['faces_in']} | {mesh['faces_out']} | {statistics.median(r[0] for r in rows):.1f} | "
            f"{statistics.median(r[1] for r in rows):.1f} | {med('load'):.1f} | {design:.1f} | {cut:.1f} | "
            f"{export:.1f} | {mo.get('volume_rel_error', float('nan')):.1e} | {dev_pct} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
