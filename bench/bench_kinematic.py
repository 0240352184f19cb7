"""Benchmark of the kinematic stage (not a timed test): T_I, T_K and success rate over seeds.

    .venv/bin/python bench/bench_kinematic.py [--seeds 20] [--de-seeds 5] [--de-time-limit 120] [--modes fast,de]

Cases: the built-in sphere (r = 50 mm) with K = 4, 6, 9, 12, 15 evenly spread directions (preset
sphereK) and the torus (50/22 mm) with K = 6.  T_I = timings["init"] (shape probe from the build123d
solid, reference sphere, cone partition, arcs), T_K = timings["kinematic"] (search + Algorithm 1 on
the returned model), both measured in process as the CLI reports them; medians over the seeds.
A run counts as a success when the result is valid (Algorithm 1 on contacts rebuilt from the
returned teeth: unique coordinate motion along the requested directions, no blocking contact).
The paper's Table 1 kinematic times (C++, 2.5 GHz laptop) are printed beside ours.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.kinematic_design.kinematic import design_kinematic  # noqa: E402
from core.kinematic_design.presets import preset_directions  # noqa: E402
from core.shapes import builtin_shape  # noqa: E402

# paper Table 1, kinematic-design time T_K in minutes (None: not reported for that case)
PAPER_TK_MIN = {
    ("sphere", 4): None,
    ("sphere", 6): None,
    ("sphere", 9): 0.44,
    ("sphere", 12): 0.56,
    ("sphere", 15): 1.96,
    ("torus", 6): 1.89,
}
CASES = [("sphere", 4), ("sphere", 6), ("sphere", 9), ("sphere", 12), ("sphere", 15), ("torus", 6)]
TARGET_S = {4: 0.1, 6: 0.1, 9: None, 12: None, 15: 0.5}


def run_case(shape_name: str, k: int, mode: str, seeds: list[int], time_limit: float | None) -> dict:
    solid = builtin_shape(shape_name)
    directions = preset_directions(k)
    t_i, t_k, c_k, ok, margins, sigma, thin_runs, thin_teeth = [], [], [], 0, [], [], 0, 0
    for s in seeds:
        r = design_kinematic(solid, directions, seed=s, mode=mode, time_limit=time_limit)
        t_i.append(r.timings["init"])
        t_k.append(r.timings["kinematic"])
        c_k.append(r.timings.get("kinematic_cpu", float("nan")))
        if r.valid:
            ok += 1
            margins.append(r.margin)
            sigma.append(r.objective.get("sigma_ratio", 0.0))
            thin_runs += bool(r.thin.get("fallback"))
            thin_teeth += int(r.thin.get("teeth", 0))
    return {
        "T_I": statistics.median(t_i),
        "T_K": statistics.median(t_k),
        "T_K_max": max(t_k),
        "T_K_cpu": statistics.median(c_k),
        "valid": ok,
        "n": len(seeds),
        "margin_min": min(margins) if margins else None,
        "sigma_med": statistics.median(sigma) if sigma else None,
        "thin_runs": thin_runs,
        "thin_teeth": thin_teeth,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds per case in fast mode (default 20)")
    ap.add_argument("--de-seeds", type=int, default=5, help="seeds per case in DE mode (default 5: DE is slow)")
    ap.add_argument("--de-time-limit", type=float, default=120.0, help="seconds per DE run (default 120)")
    ap.add_argument("--modes", default="fast,de", help="comma-separated: fast, de")
    ap.add_argument("--cases", default=None, help="e.g. sphere:4,sphere:15,torus:6 (default: all)")
    args = ap.parse_args(argv)
    cases = CASES if not args.cases else [(c.split(":")[0], int(c.split(":")[1])) for c in args.cases.split(",")]
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    header = (
        f"{'shape':7} {'K':>3} {'mode':5} {'valid':>7} {'T_I med s':>10} {'T_K med s':>10} {'T_K max s':>10} "
        f"{'T_K cpu s':>10} {'target s':>9} {'paper T_K':>10} {'min margin':>11} {'sigma med':>10} {'thin runs':>10}"
    )
    print(header)
    print("-" * len(header))
    t0 = time.perf_counter()
    for mode in modes:
        n = args.seeds if mode == "fast" else args.de_seeds
        limit = None if mode == "fast" else args.de_time_limit
        for shape_name, k in cases:
            res = run_case(shape_name, k, mode, list(range(n)), limit)
            paper = PAPER_TK_MIN.get((shape_name, k))
            target = TARGET_S.get(k) if shape_name == "sphere" else (0.1 if k <= 6 else None)
            tgt = "" if target is None else f"{target:.2f}"
            pap = "" if paper is None else f"{paper:.2f} min"
            mar = "" if res["margin_min"] is None else f"{res['margin_min']:.2f} mm"
            sig = "" if res["sigma_med"] is None else f"{res['sigma_med']:.3f}"
            thin = f"{res['thin_runs']} ({res['thin_teeth']})"
            print(
                f"{shape_name:7} {k:>3} {mode:5} {res['valid']:>3}/{res['n']:<3} {res['T_I']:>10.3f} "
                f"{res['T_K']:>10.3f} {res['T_K_max']:>10.3f} {res['T_K_cpu']:>10.3f} {tgt:>9} {pap:>10} {mar:>11} {sig:>10} {thin:>10}",
                flush=True,
            )
    print(
        f"(total {time.perf_counter() - t0:.0f} s; T_K cpu = process CPU time of the same stage (wall time "
        "includes waiting for a core on a shared machine); margin = smallest tooth margin used, nominal 2 % of the "
        "bounding-box diagonal, of the pairs the design has teeth on; sigma = sigma_min/sigma_max of the sliding rows; "
        "thin runs = valid runs that fell back to teeth making walls thinner than the nominal margin (no valid design "
        "without them), in brackets their thin teeth in all (result.thin))"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
