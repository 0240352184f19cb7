"""T_R (realization time) per shape: median over repeats, with the stage breakdown.

Models come from the kinematic stage (core.kinematic_design.kinematic.design_kinematic, seed 0) so the
teeth are those a design would realize; `--hand` uses the hand-made example model instead.
The thin-material rule is measured but not enforced here (allow_thin, no repair rounds).
Run:  .venv/bin/python bench/bench_realize.py [--repeats 3] [--hand] [--only sphere-4,torus-6]
Times in seconds; the paper's Table 1 totals (minutes) are printed beside for scale.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.realize import realize  # noqa: E402
from tests.example_model import example_model  # noqa: E402
from core.shapes import builtin_shape  # noqa: E402

CASES = [
    ("sphere", 4),
    ("sphere", 6),
    ("sphere", 9),
    ("sphere", 12),
    ("sphere", 15),
    ("torus", 4),
    ("torus", 6),
    ("bowl", 4),
    ("bunny", 3),
]
PAPER_TOTAL_MIN = {
    ("sphere", 6): 2.11,
    ("sphere", 9): 1.61,
    ("sphere", 12): 0.97,
    ("sphere", 15): 2.51,
    ("torus", 6): 3.56,
    ("bowl", 4): 1.80,
}


def shape_and_directions(name: str, k: int):
    """The solid and the kinematic stage's directions: the bundled bunny scan with the demo's
    directions (as `coordasm demo` loads it), else a built-in shape with K spread directions."""
    if name == "bunny":
        from core.cli.demo_cmd import BUNNY, BUNNY_DIRECTIONS
        from core.io.shape_input import load_shape

        return load_shape(str(BUNNY)).solid, BUNNY_DIRECTIONS
    return builtin_shape(name), k


def model_for(shape, k, hand: bool):
    if hand:
        from core.kinematic_design.presets import preset_directions

        return example_model(shape, preset_directions(k), teeth_per_pair=2)
    from core.kinematic_design.kinematic import design_kinematic

    kin = design_kinematic(shape, k, seed=0)
    if kin.model is None:
        raise RuntimeError(f"kinematic stage found no model: {kin.reason}")
    return kin.model


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--hand", action="store_true", help="hand-made example teeth instead of the kinematic stage")
    ap.add_argument("--only", default="", help="comma list like sphere-4,torus-6")
    ap.add_argument("--clearance", type=float, default=0.0)
    ap.add_argument("--no-motion", action="store_true", help="skip the finite-motion sampling")
    ap.add_argument("--verify", action="store_true", help="also run core.verify on the nominal parts")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    only = {tuple((s.split("-")[0], int(s.split("-")[1]))) for s in a.only.split(",") if s}
    rows = []
    for name, k in CASES:
        if only and (name, k) not in only:
            continue
        shape, dirs = shape_and_directions(name, k)
        model = model_for(shape, dirs, a.hand)
        runs = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            # the thin-material rule is measured, not enforced (no repairs), so every case builds
            r = realize(
                shape, model, clearance=a.clearance, motion_check=not a.no_motion, allow_thin=True, thin_repairs=0
            )
            runs.append((time.perf_counter() - t0, r))
        med = statistics.median(t for t, _ in runs)
        r = runs[0][1]
        stages = {s: statistics.median(x.timings.get(s, 0.0) for _, x in runs) for s in r.timings}
        rows.append(
            {
                "shape": name,
                "K": k,
                "teeth": sum(len(p.teeth) for p in r.model.pairs),
                "T_R_median_s": med,
                "T_R_runs_s": [t for t, _ in runs],
                "stages_median_s": stages,
                "volume_rel_error": r.checks["tiling"]["volume_rel_error"],
                "islands_merged": len(r.checks["islands"]["merged"]),
                "thin_teeth": len(r.checks["teeth"]["thin"]),
                "thin_rule_ok": r.checks["thickness"]["ok"],
                "free_distance_mm": r.checks.get("finite_motion", {}).get("free_distance"),
                "paper_total_min": PAPER_TOTAL_MIN.get((name, k)),
            }
        )
        if a.verify:
            from core.verifier import verify

            t0 = time.perf_counter()
            rep = verify(r.nominal_parts, directions=r.model.directions).to_dict()
            rows[-1].update(
                verify_s=time.perf_counter() - t0,
                unique_coordinate_motion=rep["unique_coordinate_motion"],
                verify_reason=rep["reason"],
            )
        if not a.json:
            x = rows[-1]
            st = " ".join(f"{s}={v:.2f}" for s, v in stages.items() if s != "total")
            paper = f"paper total {x['paper_total_min']} min" if x["paper_total_min"] else ""
            ver = f"  verify: {x['unique_coordinate_motion']} ({x['verify_s']:.1f} s)" if a.verify else ""
            print(
                f"{name:7s} K={k:<3d} teeth={x['teeth']:<3d} T_R median {med:6.2f} s  "
                f"(vol err {x['volume_rel_error']:.1e}, islands {x['islands_merged']}, thin rule "
                f"{'ok' if x['thin_rule_ok'] else 'broken'})  {st}  {paper}{ver}",
                flush=True,
            )
    if a.json:
        print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
