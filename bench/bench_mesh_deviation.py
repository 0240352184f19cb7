"""The STEP's deviation from a mesh input: face count, Hausdorff share and load time per mesh (issue 11 item 2).

    PYTHONPATH=. .venv/bin/python bench/bench_mesh_deviation.py [FILE ...] [--runs 3] [--mesh-faces 5000]

Default files: tests/data/meshes/*.obj (pass ../shared/data/meshes/stanford-bunny.obj for the full bunny).
Each mesh is loaded as `coordasm design` loads it (core.io.mesh.prepare_full_mesh: repair, crossing test,
simplification to the 0.2 % budget; crossing meshes such as the cow with --allow-self-intersection, said in
the row).  Prints one row per mesh: the repaired and the simplified face count, the face counts tried, the
reported deviation (share of the bounding-box diagonal), an independent check of it (trimesh: 20k area samples
plus every vertex of each surface, exact distance to the other by trimesh.proximity, both directions), and
the median CPU and wall seconds of the whole load and of its simplification step.  Meshes that are refused
get a row with the refusal.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def independent_share(full: tuple[np.ndarray, np.ndarray], simplified: tuple[np.ndarray, np.ndarray]) -> float:
    """Two-sided sampled Hausdorff distance / bbox diagonal of `full`, by trimesh's sampler and proximity."""
    import trimesh

    a, b = (trimesh.Trimesh(*m, process=False) for m in (full, simplified))
    worst = 0.0
    for x, y, seed in ((a, b, 1), (b, a, 2)):
        p, _ = trimesh.sample.sample_surface(x, 20_000, seed=seed)
        p = np.concatenate([p, x.vertices[np.unique(x.faces)]])
        worst = max(worst, float(trimesh.proximity.closest_point(y, p)[1].max()))
    return worst / float(np.linalg.norm(np.ptp(full[0], axis=0)))


def bench_one(path: Path, runs: int, mesh_faces: int) -> str:
    """One table row for the mesh at `path`."""
    from core.errors import InputError
    from core.io.mesh import prepare_full_mesh

    allow = False
    cpu, wall, simp = [], [], []
    for _ in range(runs):
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            m = prepare_full_mesh(str(path), mesh_faces=mesh_faces, allow_self_intersection=allow)
        except InputError as exc:
            if "self-intersecting" not in str(exc) or allow:
                return f"| {path.stem} | refused: {str(exc)[:90]} |"
            allow = True  # the cow: a few crossing triangles; designed with --allow-self-intersection
            c0, w0 = time.process_time(), time.perf_counter()
            m = prepare_full_mesh(str(path), mesh_faces=mesh_faces, allow_self_intersection=allow)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        simp.append(m.report.timings["decimate"])
    r = m.report
    tried = ",".join(str(a["target"]) for a in r.simplify_attempts if a["method"] != "pyfqmr") or "-"
    share = r.deviation["share"] if r.deviation else 0.0
    check = independent_share((m.full_vertices, m.full_faces), (m.vertices, m.faces)) if r.decimated else 0.0
    name = path.stem + (" (allow crossings)" if allow else "")
    return (
        f"| {name} | {len(m.full_faces)} | {len(m.faces)} | {tried} | {r.simplifier or '-'} | "
        f"{100 * share:.3f} | {100 * check:.3f} | {statistics.median(cpu):.1f} | {statistics.median(wall):.1f} | "
        f"{statistics.median(simp):.1f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path, help="mesh files (default: tests/data/meshes/*.obj)")
    ap.add_argument("--runs", type=int, default=1, help="repeats per mesh (medians)")
    ap.add_argument("--mesh-faces", type=int, default=5000, help="the first face count tried")
    args = ap.parse_args()
    files = args.files or sorted((ROOT / "tests" / "data" / "meshes").glob("*.obj"))
    print(
        "| mesh | faces | STEP faces | counts tried | simplifier | deviation % | check % | load CPU s | "
        "load wall s | simplify wall s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in files:
        print(bench_one(path, args.runs, args.mesh_faces), flush=True)


if __name__ == "__main__":
    main()
