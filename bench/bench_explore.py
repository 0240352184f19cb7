"""Benchmark of `core.explore` on Dask: designs per minute with 1 and 2 local workers, memory per worker,
and where the CPU time goes (client against workers).

    .venv/bin/python bench/bench_explore.py [--shape box] [--parts 3] [--budget 6] [--repeats 1]

Each row: a fresh LocalCluster (one single-threaded worker process per core used), its workers warmed
up (modules imported) before the clock starts, then one exploration of `budget` candidates.  Designs per
minute = budget / wall time of the exploration (median over repeats); speed-up against 1 worker.  Memory:
the largest peak RSS of a worker process.  Client CPU: CPU seconds of this process during the run (it
should be a small fraction of the workers' CPU: the designs run in the workers).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path


def _warm() -> int:
    import resource

    import build123d  # noqa: F401

    import core.pipeline  # noqa: F401
    import core.render  # noqa: F401
    from core.kinematic_design.kinematic import design_kinematic  # noqa: F401
    from core.realize import realize  # noqa: F401

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def _peak_rss_kb() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def run_once(workers: int, args) -> dict:
    import core.explore as ex
    from core.explore.cluster import open_client

    with open_client(workers=workers) as client, tempfile.TemporaryDirectory(prefix="bench-explore-") as tmp:
        client.wait_for_workers(workers)
        client.run(_warm)
        t0 = time.perf_counter()
        res = ex.explore(
            args.shape,
            parts=args.parts,
            out=Path(tmp) / "run",
            budget=args.budget,
            seeds=[0, 1],
            teeth=[3, 4],
            client=client,
            progress=False,
        )
        wall = time.perf_counter() - t0
        rss = max(client.run(_peak_rss_kb).values()) / 1024.0
    return {
        "wall": wall,
        "designs": res.new,
        "valid": sum(1 for r in res.rows if r["valid"]),
        "client_cpu": res.client_cpu,
        "worker_cpu": res.worker_cpu,
        "rss_mb": rss,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", default="box")
    ap.add_argument("--parts", type=int, default=3)
    ap.add_argument("--budget", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--workers", default="1,2")
    args = ap.parse_args()
    rows = []
    for w in [int(x) for x in args.workers.split(",")]:
        runs = [run_once(w, args) for _ in range(args.repeats)]
        med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
        med["workers"] = w
        med["per_min"] = 60.0 * med["designs"] / med["wall"]
        rows.append(med)
    base = rows[0]["per_min"]
    print(f"explore {args.shape} K={args.parts}, budget {args.budget}, medians of {args.repeats} run(s)\n")
    print(
        "| workers | designs (valid) | wall s | designs/min | speed-up | client CPU s | workers' CPU s | "
        "client/workers CPU | peak RSS per worker MB |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['workers']} | {r['designs']:.0f} ({r['valid']:.0f}) | {r['wall']:.1f} | {r['per_min']:.2f} | "
            f"{r['per_min'] / base:.2f}x | {r['client_cpu']:.2f} | {r['worker_cpu']:.1f} | "
            f"{r['client_cpu'] / max(r['worker_cpu'], 1e-9):.1%} | {r['rss_mb']:.0f} |"
        )


if __name__ == "__main__":
    main()
