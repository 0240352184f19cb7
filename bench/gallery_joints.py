"""The joint gallery of docs/joints.md: every gallery joint designed in cnc3 mode, pictured, summarised.

    .venv/bin/python bench/gallery_joints.py [--only joint_l,joint_t] [--tool-radius 3] [--clearance 0.2]

--only reruns those joints and keeps the other rows of docs/joints.json (rerun all after changing R or C).
A joint whose partition refuses cnc3 is designed in the default process with the same clearance, and its
row says so and why.

Each joint is built from its members (core/joints/gallery.py), designed with
`core.design(members, process="cnc3", tool_radius=R, clearance=C)`, and every valid design is pictured
(assembled, exploded, motion sequence, contacts by class) with core/render.  docs/joints.md gets one section
per joint: the verdict, the time, and the machining summary (setups per part, cut area per setup).  A joint
that cannot be made is listed with its reason.  Times are wall-clock seconds on the machine that runs this;
rendering is not counted.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOINTS = [
    "joint_l",
    "joint_t",
    "joint_splice",
    "joint_corner",
    "joint_post2",
    "joint_post4_held",
    "joint_post4_two_heights",
    "joint_cross4_flat",
    "joint_node4",
    "joint_post120",
    "joint_cabinet",
]
TITLES = {
    "joint_l": "two-beam L corner",
    "joint_t": "rail into a post (T)",
    "joint_splice": "splice of two beams",
    "joint_corner": "three-beam corner",
    "joint_post2": "post with two beams (post held)",
    "joint_post4_held": "post with four beams at one height (post held)",
    "joint_post4_two_heights": "post with four beams at two heights (post held)",
    "joint_cross4_flat": "flat cross of four rails",
    "joint_node4": "four-beam space node",
    "joint_post120": "two beams at 120 degrees on a post",
    "joint_cabinet": "cabinet corner (three 18 mm boards)",
}


def run_joint(name: str, tool_radius: float, clearance: float, pictures: Path) -> dict:
    """Design one joint in cnc3 mode and render it; a JSON-able row."""
    import core
    from core.errors import InputError
    from core.joints.gallery import GALLERY
    from core.pipeline import DesignFailed
    from core.render.pictures import regions_for_render, render_design

    row: dict = {"joint": name, "title": TITLES[name], "process": "cnc3"}
    t0 = time.perf_counter()
    try:
        try:
            result = core.design(GALLERY[name](), process="cnc3", tool_radius=tool_radius, clearance=clearance)
        except InputError as exc:  # cnc3 refused for this joint's partition: the row shows the default process
            row.update(process="default", cnc3_refused=str(exc))
            t0 = time.perf_counter()
            result = core.design(GALLERY[name](), clearance=clearance)
    except DesignFailed as exc:
        row.update(
            valid=False, reason=exc.result.reason if exc.result is not None else str(exc), wall=time.perf_counter() - t0
        )
        return row
    row["wall"] = time.perf_counter() - t0
    rec = result.record
    row.update(
        valid=bool(result.valid),
        reason=result.reason,
        labels=[p["label"] for p in rec["parts"]],
        held=rec.get("held"),
        directions=[[round(x, 4) for x in d] for d in rec["directions"]],
        machining=[p.get("machining") for p in rec["parts"]],
        teeth=(
            sum(len(p.get("teeth", [])) for p in rec["interface"].get("pairs", []))
            if rec.get("interface")
            else len(rec["kinematic"]["teeth"])
        ),  # a partition beyond cones lists its teeth there
        thin=(rec.get("thin_material") or {}).get("ok"),
        tau=(rec.get("thin_material") or {}).get("tau"),
        smallest_section=_smallest_section(rec),
    )
    regions = result.report.extra.get("regions", [])
    pics = render_design(
        result.parts,
        result.directions,
        pictures / name,
        frames=4,
        regions=regions_for_render(regions, result.parts),
        title=TITLES[name],
    )
    row["pictures"] = {
        k: str(Path(v).relative_to(ROOT / "docs"))
        for k, v in pics.items()
        if k in ("assembled", "exploded", "sequence", "contacts")
    }
    return row


def _smallest_section(rec: dict) -> float | None:
    """The narrowest contact region (mm, core.fabrication.holding); a partition beyond cones: its smallest
    tooth width or depth (its record's teeth)."""
    width = (rec.get("holding") or {}).get("min_section_width")
    teeth = [t for t in rec.get("kinematic", {}).get("teeth", []) if isinstance(t, dict) and "width_mm" in t]
    if width is None and teeth:
        width = min(min(t["width_mm"], t["depth_mm"]) for t in teeth)
    return width


def _setups(m: dict) -> str:
    beds = m.get("bed_area_per_setup") or [None] * len(m["setups"])
    return "; ".join(
        f"({', '.join(f'{x:.2f}' for x in s)}) {a:.0f} mm²" + (" (fixture)" if bed is not None and bed <= 0 else "")
        for s, a, bed in zip(m["setups"], m["cut_area_per_setup"], beds)
    )


def write_doc(rows: list[dict], tool_radius: float, clearance: float, path: Path) -> None:
    lines = [
        "# Joint gallery (cnc3)",
        "",
        f"Generated by `bench/gallery_joints.py`: each joint built from its members (`core/joints/gallery.py`) "
        f"and designed with `--process cnc3 --tool-radius {tool_radius:g} --clearance {clearance:g}` (a flat "
        "end mill of that radius, 3 axes, at most 3 setups per part). Every valid design passed Algorithm 1 on "
        "its final B-rep, the tiling check, the thin-material rule and the independent cuttability checker "
        "(`core/fabrication/cnc3.py`). A setup is a tool-axis direction in the model frame (the tool comes "
        'from +d); the cut area per setup is what that setup machines; "(fixture)": no flat face of the part lies '
        "on the bed in that setup (a mitre's or a 45° setup), so it is held on an angle plate or in a vee block.",
        "",
        "| joint | valid | time (s) | parts | setups per part | teeth |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        setups = ", ".join(str(len(m["setups"])) for m in r.get("machining") or [] if m) or (
            "default process" if r.get("process") == "default" else "–"
        )
        lines.append(
            f"| {r['title']} | {'yes' if r['valid'] else 'no'} | {r['wall']:.1f} | "
            f"{len(r.get('labels') or []) or '–'} | {setups} | {r.get('teeth', '–')} |"
        )
    for r in rows:
        lines += ["", f"## {r['title']} (`{r['joint']}`)", ""]
        if not r["valid"]:
            lines += [f"Not made: {r['reason']}"]
            continue
        if r.get("process") == "default":
            lines += [
                f"Designed in the default process with the same clearance; cnc3 is refused: {r['cnc3_refused']}",
                "",
            ]
        lines += [f"{r['reason']}. Directions: {r['directions']}.", ""]
        lines += ["| part | held | setups (tool axis) and cut area | dogbones |", "|---|---|---|---|"]
        for k, (label, m) in enumerate(zip(r["labels"], r["machining"])):
            held = "yes" if r["held"] and r["held"][k] else ""
            dogbones = len(m["dogbones"]) if m and m.get("dogbones") else ""
            lines.append(f"| {label} | {held} | {_setups(m) if m else '–'} | {dogbones} |")
        pics = r.get("pictures", {})
        lines += [""] + [f"![{r['joint']} {k}]({v})" for k, v in pics.items()]
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(JOINTS))
    ap.add_argument("--tool-radius", type=float, default=3.0)
    ap.add_argument("--clearance", type=float, default=0.2)
    ap.add_argument("--doc", default=str(ROOT / "docs" / "joints.md"))
    args = ap.parse_args(argv)
    pictures = ROOT / "docs" / "gallery" / "joints"
    table = ROOT / "docs" / "joints.json"
    # --only reruns those joints; the other rows are kept from the last run (same R and C)
    kept = {r["joint"]: r for r in json.loads(table.read_text())} if table.exists() else {}
    for name in args.only.split(","):
        row = run_joint(name, args.tool_radius, args.clearance, pictures)
        setups = [len(m["setups"]) for m in row.get("machining") or [] if m]
        print(
            f"{name:24s} valid={row['valid']!s:5s} {row['wall']:6.1f} s  setups={setups} "
            f"smallest section={row.get('smallest_section')} tau={row.get('tau')}  {row['reason'][:90]}",
            flush=True,
        )
        kept[name] = row
    rows = [kept[n] for n in JOINTS if n in kept]
    table.write_text(json.dumps(rows, indent=1))
    write_doc(rows, args.tool_radius, args.clearance, Path(args.doc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
