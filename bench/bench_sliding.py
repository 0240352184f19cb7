"""Joints that hold by their faces (issue #10 item 7): sliding contact area and share, before and after
the pipeline ranks its valid candidates by them, and the share predicted from the kinematic model.

    .venv/bin/python bench/bench_sliding.py                    # every row
    .venv/bin/python bench/bench_sliding.py --only bowl sphere6

Per row, `core.design` is run once; every valid candidate it built is listed with its holding section
(core.fabrication.holding, measured on the final parts).  "before" is the first valid candidate in
kinematic order, "after" the one it keeps (largest sliding share, then widest smallest tooth section).
"predicted" is the chosen candidate's share predicted from its interface model alone
(core.kinematic_design.holding_predict, which orders the kinematic candidates), next to the measured one.  The bowl is compared with its mortise-and-tenon
cut (core.shapes.mortise_tenon_bowl, the paper's Fig. 13: 14.7 / 3.1 = 4.74x).  Gallery joints run in
cnc3 mode (R 3 mm, C 0.2 mm), where every tooth must be >= 2R wide.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

R, C = 3.0, 0.2
PREDICTION_TOL = 0.02  # stated tolerance of the predicted sliding share against the B-rep's (share, not %)
ROWS = {  # key: (title, shape, options)
    # the bowl with the defaults: the centre search puts the cone centre on its axis of revolution, and a
    # pair gets as many fingers as fit (core.kinematic_design.fingers.PER_PAIR, whatever teeth_per_pair)
    "bowl": ("dog bowl K=3", "bowl", {"preset": "planar3"}),
    # the user's sphere on the bowl's axis: the mortise-and-tenon cut's sector planes, radius 4 (Table 1's row)
    "bowl_axis": (
        "dog bowl K=3, the user's centre on its axis",
        "bowl",
        {"preset": "planar3", "sphere": {"center": [0.0, 0.0, -43.0], "radius": 4.0}},
    ),
    "sphere6": ("sphere K=6", "sphere", {"preset": "octa6"}),
    "bunny": ("bunny demo K=3", "bunny", {}),
    "joint_l": ("L corner, cnc3", "joint_l", {"process": "cnc3", "tool_radius": R, "clearance": C}),
    "joint_corner": ("3-beam corner, cnc3", "joint_corner", {"process": "cnc3", "tool_radius": R, "clearance": C}),
    "joint_node4": ("space node, cnc3", "joint_node4", {"process": "cnc3", "tool_radius": R, "clearance": C}),
}


def mortise_tenon_sliding() -> float:
    import core
    from core.fabrication.holding import holding_section
    from core.shapes import mortise_tenon_bowl

    parts, dirs = mortise_tenon_bowl(parts=3)
    return holding_section(core.verify(parts, directions=dirs))["sliding_area"]


def run_row(key: str) -> dict:
    import core
    from core.joints.gallery import GALLERY
    from core.pipeline import DesignFailed

    from core.cli.demo_cmd import BUNNY, BUNNY_DIRECTIONS
    from core.kinematic_design.holding_predict import predict_holding
    from core.model.shape_probe import ShapeProbe
    from core.process.options import make_process

    title, shape, opts = ROWS[key]
    if shape == "bunny":  # the demo's mesh and directions
        shape, opts = str(BUNNY), {**opts, "directions": BUNNY_DIRECTIONS}
    shape = GALLERY[shape]() if shape in GALLERY else shape
    t0 = time.perf_counter()
    try:
        res = core.design(shape, **opts)
    except DesignFailed as exc:
        return {"key": key, "title": title, "failed": str(exc)[:160], "time": time.perf_counter() - t0}
    rec = res.record
    valid = [t for t in rec["candidates_tried"] if t["result"] == "valid"]
    models = [*res.kinematic.candidates]
    if res.kinematic.model is not None and not any(m is res.kinematic.model for m in models):
        models.insert(0, res.kinematic.model)  # as the pipeline lists them (core.pipeline._candidate_models)
    # as the kinematic stage predicts it: for the teeth the realization builds (cnc3's rounded corners)
    proc = make_process(opts.get("process", "default"), opts.get("tool_radius"), clearance=opts.get("clearance", 0.0))
    pred = predict_holding(
        models[rec["chosen_candidate"]],
        ShapeProbe.from_any(res.shape),
        tooth_corner=proc.tooth_corner,
        clearance=opts.get("clearance", 0.0),
    )
    return {
        "key": key,
        "title": title,
        "time": time.perf_counter() - t0,
        "candidates": valid,
        "before": valid[0]["sliding_share"],
        "after": rec["holding"]["sliding_share"],
        "holding": rec["holding"],
        "chosen": rec["chosen_candidate"],
        "predicted": pred.sliding_share,
        "predicted_area": pred.sliding_area,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=sorted(ROWS), help="rows to run")
    args = ap.parse_args(argv)
    keys = args.only or list(ROWS)
    rows = [run_row(k) for k in keys]
    print(
        "| design | valid candidates: sliding share | before | after | predicted (sliding mm²) | sliding mm² | "
        "contact mm² | worst interface | smallest section (mm) | time (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "failed" in r:
            print(f"| {r['title']} | failed: {r['failed']} | – | – | – | – | – | – | – | {r['time']:.1f} |")
            continue
        h = r["holding"]
        cands = "; ".join(f"#{c['rank'] + 1} {100 * c['sliding_share']:.0f} %" for c in r["candidates"])
        print(
            f"| {r['title']} | {cands} | {100 * r['before']:.0f} % | {100 * r['after']:.0f} % | "
            f"{100 * r['predicted']:.0f} % ({r['predicted_area']:.0f}) | {h['sliding_area']:.0f} | {h['area']:.0f} | {100 * h['min_sliding_share']:.0f} % | "
            f"{h['min_section_width']:.3g} | {r['time']:.1f} |"
        )
    by = {r["key"]: r for r in rows}
    bowls = [k for k in ("bowl", "bowl_axis") if k in by]
    mt = mortise_tenon_sliding() if bowls else None
    for k in bowls:
        ours = by[k].get("holding", {}).get("sliding_area")
        ratio = f"{ours / mt:.2f}x" if ours else "– (no valid bowl design)"
        print(
            f"\nFig. 13: {by[k]['title']}: {ours if ours is None else round(ours)} mm² sliding against the "
            f"mortise-and-tenon cut's {mt:.0f} mm²: {ratio} (paper 4.74x)"
        )
    for r in rows:  # the kinematic stage ranks by the prediction: how far is it from what is built?
        if "holding" in r:
            err = abs(r["predicted"] - r["after"])
            print(
                f"{r['title']}: predicted share {100 * r['predicted']:.1f} %, measured {100 * r['after']:.1f} % "
                f"({'within' if err <= PREDICTION_TOL else 'OUTSIDE'} {100 * PREDICTION_TOL:.0f} points)"
            )
    for r in rows:
        if "process" in ROWS[r["key"]][2] and "holding" in r:
            w = r["holding"]["min_section_width"]
            print(
                f"{r['title']}: smallest contact section {w:.3g} mm "
                f"({'>=' if w >= 2 * R - 1e-6 else '<'} 2R = {2 * R:g} mm)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
