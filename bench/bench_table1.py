"""Table 1 of the paper, rerun end to end: design every shape, time the stages, picture every row.

    .venv/bin/python bench/bench_table1.py                 # all rows, writes docs/table1.md + docs/gallery.md
    .venv/bin/python bench/bench_table1.py --only sphere6 bowl mortise_tenon --no-docs

Each row runs `core.design(shape, directions | preset, seed, teeth_per_pair)` in its own child process
(a crash or hang in OCCT costs one row, not the table; `--timeout` seconds per row) and reports
K, M (faces per pair allowed, the paper's M), teeth (sliding-face prisms in the chosen model), the
stage times T_I (initialisation: reference sphere, cones), T_K (kinematic search), T_R (B-rep
realization plus the final Algorithm-1 check on the B-rep), T_Sigma (everything, loading included),
the sliding and separating contact area measured on the final B-rep (mm^2), the verdict, the paper's
total time and the speed-up paper / ours (target: >= 10x on this 2-core machine).

The Fig. 13 comparison: total sliding contact area of our dog-bowl design against the same bowl
cut into sectors joined by mortise-and-tenon joints (`core.shapes.mortise_tenon_bowl`), both
measured by `core.verify` on the B-rep with the same directions (paper: 14.7 vs 3.1).

Times are wall-clock seconds on whatever machine runs this; rendering is not counted.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# The repo's own copies (tests/data/meshes/README.md says where they come from); COORDASM_MESHES overrides.
MESHES = Path(os.environ.get("COORDASM_MESHES", ROOT / "tests" / "data" / "meshes"))


@dataclass
class Row:
    key: str
    title: str
    shape: str  # built-in name or mesh file
    preset: str | None = None  # a preset name, or None when `directions` (the shape's own) are used
    paper_min: float | None = None  # the paper's T_Sigma in minutes (None: not in the paper)
    note: str = ""
    options: dict | None = None  # extra keyword arguments of core.design for this row


def _bunny() -> str:
    return str(ROOT / "Resources" / "examples" / "bunny.obj")


# K for rows the paper's text gives no part count for are our choice (noted in the table).
ROWS = [
    Row("sphere4", "sphere", "sphere", "tetra4", None, "not a Table 1 row; K = 4 baseline"),
    Row("sphere6", "sphere", "sphere", "octa6", 2.11),
    Row("sphere9", "sphere", "sphere", "sphere9", 1.61),
    Row("sphere12", "sphere", "sphere", "sphere12", 0.97),
    Row("sphere15", "sphere", "sphere", "sphere15", 2.51),
    Row("torus", "torus", "torus", "tetra4", 3.56, "K our choice"),
    Row("double_torus", "double torus (genus 2)", "double_torus", "tetra4", 0.20, "K our choice"),
    Row("genus4", "genus-4 disc (fertility-like)", "genus4", "tetra4", 0.71, "K our choice; stand-in for FERTILITY"),
    Row("vase", "vase", "vase", "tetra4", 1.05, "K our choice"),
    Row("house", "house", "house", "octa6", 2.91, "K our choice"),
    Row("teddy", "teddy-like", "teddy", "sphere5", 0.46, "K our choice; fused spheres"),
    Row("pumpkin", "pumpkin", "pumpkin", "octa6", 1.43, "K our choice"),
    Row(
        "bowl",
        "dog bowl",
        "bowl",
        "planar3",
        1.80,
        "K our choice (same directions as the mortise-and-tenon cut); up to 12 fingers per pair (1.4 tau wide), "
        "the cone centre on the bowl's axis as the user can ask (sphere centre (0, 0, -43), radius 4: the "
        "mortise-and-tenon cut's sector planes; the automatic centre, on the detected axis: 5.00x, "
        "docs/design.md section 15)",
        {"teeth_per_pair": 12, "sphere": {"center": [0.0, 0.0, -43.0], "radius": 4.0}},
    ),
    Row("bunny", "bunny", "@bunny", "planar3", 0.95, "scan, repaired and decimated by the loader"),
    Row(
        "cow",
        "cow",
        "@cow",
        "sphere5",
        9.84,
        "mesh in its file units (10.4 long, so areas are tiny); the file "
        "has 81 crossing triangle pairs, accepted with allow_self_intersection",
        {"allow_self_intersection": True},
    ),
    Row("joint_corner3", "joint: 3-beam corner", "joint_corner3", None, None, "each beam moves out along its axis"),
    Row(
        "joint_post4",
        "joint: post and two beams",
        "joint_post4",
        None,
        None,
        "each beam (and each half of the post) moves out along its axis",
    ),
    Row(
        "joint_cross4",
        "joint: 4-beam cross (negative example)",
        "joint_cross4",
        None,
        None,
        "expected to be impossible: the four directions form a square, so the contact graph is flexible",
    ),
    Row(
        "joint_tetra4",
        "joint: 4-beam space-frame node",
        "joint_tetra4",
        None,
        None,
        "each beam moves out along its axis",
    ),
]
ROW_BY_KEY = {r.key: r for r in ROWS}
SPECIAL = {"mortise_tenon": "dog bowl, mortise-and-tenon joints (Fig. 13 baseline)"}


def _shape_arg(row: Row) -> str:
    if row.shape == "@bunny":
        return _bunny()
    if row.shape == "@cow":
        return str(MESHES / "cow.obj")
    return row.shape


def _areas(regions) -> dict[str, float]:
    out = {"sliding": 0.0, "separating": 0.0, "blocking": 0.0}
    for r in regions or []:
        if "class" in r:
            out[r["class"]] += float(r.get("area", 0.0))
    return out


# ------------------------------------------------------------------------------------- child side


def run_row(key: str, gallery: Path | None, seed: int, teeth_per_pair: int) -> dict:
    """Design one row (in this process) and render its pictures; returns a JSON-able result."""
    import numpy as np

    from core.shapes import BUILTIN_DIRECTIONS

    if key == "mortise_tenon":
        return run_mortise_tenon(gallery)
    row = ROW_BY_KEY[key]
    shape = _shape_arg(row)
    kwargs = {"seed": seed, "teeth_per_pair": teeth_per_pair, **(row.options or {})}
    if row.preset is not None:
        kwargs["preset"] = row.preset
    else:
        kwargs["directions"] = BUILTIN_DIRECTIONS[row.shape]
    out: dict = {
        "key": key,
        "shape": shape,
        "preset": row.preset,
        "seed": seed,
        "teeth_per_pair": kwargs["teeth_per_pair"],
    }
    t0 = time.perf_counter()
    try:
        from core.pipeline import DesignFailed, design

        try:
            result = design(shape, **kwargs)
        except DesignFailed as exc:
            result = exc.result
    except Exception as exc:  # reported in the table as an error row, with the traceback in the JSON
        out.update(
            status="error",
            reason=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(),
            wall=time.perf_counter() - t0,
        )
        return out
    rec = result.record
    out["wall"] = time.perf_counter() - t0
    out["K"] = int(len(result.directions))
    out["directions"] = np.asarray(result.directions, float).tolist()
    out["timings"] = rec.get("timings", {})
    pairs = (rec.get("interface") or {}).get("pairs", [])
    out["teeth"] = int(sum(len(p.get("teeth", [])) for p in pairs))
    out["pairs"] = len(pairs)
    out["valid"] = bool(result.valid)
    out["reason"] = result.reason
    out["shape_info"] = {k: v for k, v in (result.shape_info or {}).items() if isinstance(v, (int, float, str, bool))}
    if result.valid and result.report is not None:
        regions = result.report.extra.get("regions", [])
        out["areas"] = _areas(regions)
        out["contacts"] = result.report.contact_counts()
        out["status"] = "valid"
        vols = [float(p.volume) for p in result.parts]
        out["volume_error"] = abs(sum(vols) - float(result.shape.volume)) / float(result.shape.volume)
        if gallery is not None:
            out["pictures"] = _render(result.parts, result.directions, regions, gallery / key, row.title)
    else:
        out["status"] = "failed"
    return out


def run_mortise_tenon(gallery: Path | None) -> dict:
    from core.verifier import verify
    from core.shapes import mortise_tenon_bowl

    t0 = time.perf_counter()
    parts, dirs = mortise_tenon_bowl(parts=3)
    t1 = time.perf_counter()
    report = verify(parts, directions=dirs)
    t2 = time.perf_counter()
    regions = report.extra.get("regions", [])
    out = {
        "key": "mortise_tenon",
        "K": len(parts),
        "directions": [list(d) for d in dirs],
        "timings": {"build": t1 - t0, "verify": t2 - t1, "total": t2 - t0},
        "valid": bool(report.unique_coordinate_motion),
        "reason": report.reason,
        "status": "valid" if report.unique_coordinate_motion else "failed",
        "areas": _areas(regions),
        "contacts": report.contact_counts(),
    }
    if gallery is not None:
        out["pictures"] = _render(parts, dirs, regions, gallery / "mortise_tenon", SPECIAL["mortise_tenon"])
    return out


def _render(parts, directions, regions, folder: Path, title: str) -> dict:
    from core.render.pictures import regions_for_render, render_design

    pics = render_design(parts, directions, folder, frames=4, regions=regions_for_render(regions, parts), title=title)
    from PIL import Image

    for frame in pics.get("frames", []):  # the strip shows them; keep the committed gallery small
        os.remove(frame)
    for kind in ("assembled", "exploded", "sequence", "contacts"):
        if kind in pics:  # 256-colour PNGs: a third of the size, no visible loss on flat-shaded parts
            Image.open(pics[kind]).convert("RGB").quantize(256).save(pics[kind], optimize=True)
    return {
        k: os.path.relpath(v, folder.parent.parent)
        for k, v in pics.items()
        if k in ("assembled", "exploded", "sequence", "contacts")
    }


# ------------------------------------------------------------------------------------ parent side


def run_child(key: str, args) -> dict:
    """Run one row in a fresh interpreter so a crash or hang costs only that row."""
    cmd = [
        sys.executable,
        __file__,
        "--row",
        key,
        "--seed",
        str(args.seed),
        "--teeth-per-pair",
        str(args.teeth_per_pair),
    ]
    if not args.no_docs:
        cmd += ["--gallery", str(args.docs / "gallery")]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            cmd,
            capture_output=True,
            text=True,
            timeout=args.timeout,
            cwd=ROOT,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )
    except subprocess.TimeoutExpired:
        return {
            "key": key,
            "status": "error",
            "reason": f"timed out after {args.timeout:.0f} s",
            "wall": time.perf_counter() - t0,
        }
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        return {
            "key": key,
            "status": "error",
            "reason": f"child exited {proc.returncode}: {tail}",
            "wall": time.perf_counter() - t0,
        }
    return json.loads(lines[-1])


def _fmt(x, nd=2) -> str:
    return "–" if x is None else f"{x:.{nd}f}"


def table_rows(results: list[dict]) -> list[list[str]]:
    rows = []
    for res in results:
        if res["key"] == "mortise_tenon":
            continue
        row = ROW_BY_KEY[res["key"]]
        t = res.get("timings", {}) or {}
        total = t.get("total")
        t_r = (t.get("realize") or 0.0) + (t.get("verify") or 0.0) if "realize" in t else None
        paper = row.paper_min
        ratio = (paper * 60.0 / total) if (paper and total and res.get("status") == "valid") else None
        if res.get("status") == "valid":
            verdict = "valid: unique coordinate motion"
        elif res.get("status") == "failed":
            verdict = f"failed: {res.get('reason', '')}"
        else:
            verdict = f"ERROR: {res.get('reason', '')}"
        if len(verdict) > 160:
            verdict = verdict[:157] + "..."
        areas = res.get("areas") or {}
        rows.append(
            [
                row.title,
                str(res.get("K", "–")),
                str(res.get("teeth_per_pair", "–")),
                str(res.get("teeth", "–")),
                _fmt(t.get("init"), 3),
                _fmt(t.get("kinematic"), 3),
                _fmt(t_r),
                _fmt(total),
                _fmt(areas.get("sliding"), 0) if areas else "–",
                verdict,
                _fmt(paper),
                (f"{ratio:.0f}x" if ratio and ratio >= 10 else f"{ratio:.1f}x" if ratio else "–"),
                row.note,
            ]
        )
    return rows


HEADER = [
    "model",
    "K",
    "M",
    "teeth",
    "T_I (s)",
    "T_K (s)",
    "T_R (s)",
    "T_Σ (s)",
    "sliding area (mm²)",
    "verdict",
    "paper T_Σ (min)",
    "speed-up",
    "note",
]


def print_table(rows: list[list[str]]) -> None:
    short = [r[:9] + [r[10], r[11]] for r in rows]
    head = HEADER[:9] + HEADER[10:12]
    widths = [max(len(h), *(len(r[i]) for r in short)) for i, h in enumerate(head)] if short else [len(h) for h in head]
    print("  ".join(h.ljust(w) for h, w in zip(head, widths)))
    for r, full in zip(short, rows):
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "   " + full[9])


def comparison(results: list[dict]) -> dict | None:
    by = {r["key"]: r for r in results}
    ours, mt = by.get("bowl"), by.get("mortise_tenon")
    if not ours or not mt:
        return None
    a = (ours.get("areas") or {}).get("sliding") if ours.get("status") == "valid" else None
    b = (mt.get("areas") or {}).get("sliding")
    return {
        "ours": a,
        "mortise_tenon": b,
        "ratio": (a / b) if (a and b) else None,
        "paper_ratio": 14.7 / 3.1,
        "ours_status": ours.get("status"),
        "ours_reason": ours.get("reason"),
        "mt_valid": mt.get("valid"),
        "mt_reason": mt.get("reason"),
        "mt_contacts": mt.get("contacts"),
    }


def _env_line() -> str:
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        commit = "?"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{datetime.datetime.now().strftime('%Y-%m-%d %H:%M')}, commit {commit}, {platform.machine()}, "
        f"{os.cpu_count()} CPU(s) (load average {load:.1f} when the table was written: other jobs share the "
        f"machine), Python {platform.python_version()}"
    )


def write_docs(results: list[dict], rows: list[list[str]], docs: Path, argv: list[str]) -> None:
    docs.mkdir(parents=True, exist_ok=True)
    cmp = comparison(results)
    lines = [
        "# Table 1, rerun",
        "",
        "Generated by `bench/bench_table1.py` (do not edit by hand): "
        f"`.venv/bin/python bench/bench_table1.py {' '.join(argv)}`".rstrip()
        + ".",
        "",
        f"Run: {_env_line()}. Times are wall-clock seconds per row (each row in its own process); the paper's "
        "are minutes on a 2.5 GHz laptop (C++). T_R is B-rep realization plus the final Algorithm-1 check on "
        "the B-rep; T_Σ includes loading the shape. M is the largest number of sliding faces per pair the "
        "search may use; teeth counts the sliding-face prisms in the chosen design. Sliding area is measured "
        "on the final B-rep (each contact region counted once per pair). Pictures: [gallery](gallery.md).",
        "",
        "| " + " | ".join(HEADER) + " |",
        "|" + "---|" * len(HEADER),
    ]
    for r in rows:
        lines.append("| " + " | ".join(c.replace("|", "/") for c in r) + " |")
    n_valid = sum(1 for r in results if r.get("status") == "valid" and r["key"] != "mortise_tenon")
    n_rows = sum(1 for r in results if r["key"] != "mortise_tenon")
    lines += ["", f"{n_valid} of {n_rows} rows gave a valid design."]
    fast = [r for r in rows if r[11].endswith("x")]
    n_paper = sum(1 for r in results if r["key"] in ROW_BY_KEY and ROW_BY_KEY[r["key"]].paper_min)
    if fast:
        ok = sum(1 for r in fast if float(r[11][:-1]) >= 10)
        lines.append(
            f"Speed-up against the paper (valid rows with a paper time): {ok} of {len(fast)} at least 10x "
            f"({n_paper - len(fast)} row(s) with a paper time gave no valid design)."
        )
    lines += ["", "## Fig. 13: sliding contact area, our dog bowl against mortise-and-tenon joints", ""]
    if cmp is None:
        lines.append("Not run (needs the `bowl` and `mortise_tenon` rows).")
    else:
        lines += [
            f"- ours (coordinate-motion design of the bowl): "
            f"{_fmt(cmp['ours'], 0)} mm² sliding contact"
            + ("" if cmp["ours"] is not None else f" — no valid design: {cmp['ours_reason']}"),
            f"- mortise-and-tenon (3 sectors, one 5 x 14 x 15 mm tenon per joint, same directions): "
            f"{_fmt(cmp['mortise_tenon'], 0)} mm² sliding contact; verify says: {cmp['mt_reason']}",
            f"- ratio ours / mortise-and-tenon: {_fmt(cmp['ratio'])} (paper: 14.7 / 3.1 = {cmp['paper_ratio']:.2f})",
        ]
    (docs / "table1.md").write_text("\n".join(lines) + "\n")

    g = [
        "# Gallery",
        "",
        "Generated by `bench/bench_table1.py` with `coordasm`'s renderer (`core/render`): for "
        "every Table 1 row the assembled design, the exploded view with the motion arrows, the disassembly sequence, and the contacts "
        "coloured by class (green sliding, blue separating, red blocking) on the exploded parts. "
        "Numbers: [table1.md](table1.md).",
        "",
    ]
    for res in results:
        key = res["key"]
        title = SPECIAL.get(key) or ROW_BY_KEY[key].title
        k = res.get("K", "?")
        g += [f"## {title} (K = {k})", ""]
        if res.get("status") != "valid" and key != "mortise_tenon":
            g += [f"No picture: {res.get('status')}: {res.get('reason', '')}", ""]
            continue
        areas = res.get("areas") or {}
        t = (res.get("timings") or {}).get("total")
        g.append(
            f"{res.get('reason', '')}. Sliding area {_fmt(areas.get('sliding'), 0)} mm², separating "
            f"{_fmt(areas.get('separating'), 0)} mm²" + (f"; T_Σ {t:.2f} s." if t else ".")
        )
        g.append("")
        pics = res.get("pictures") or {}
        pair = [f'<img src="{pics[k]}" alt="{title}: {k}" width="49%">' for k in ("assembled", "exploded") if k in pics]
        if pair:
            g += [" ".join(pair), ""]
        for kind in ("sequence", "contacts"):
            if kind in pics:
                g += [f"![{title}: {kind}]({pics[kind]})", ""]
    (docs / "gallery.md").write_text("\n".join(g) + "\n")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--only", nargs="+", metavar="KEY", help=f"rows to run: {', '.join([r.key for r in ROWS] + list(SPECIAL))}"
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--teeth-per-pair", type=int, default=3, help="paper M: sliding faces per pair allowed (default 3)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per row (default 900)")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs", help="where table1.md, gallery.md, gallery/ go")
    ap.add_argument("--no-docs", action="store_true", help="print only; write no docs and no pictures")
    ap.add_argument("--json", type=Path, help="also write all row results to this JSON file")
    ap.add_argument(
        "--update",
        type=Path,
        metavar="JSON",
        help="start from the results in this JSON file (from --json), rerun only --only rows, "
        "and write the merged table (and the JSON back)",
    )
    ap.add_argument(
        "--docs-only", action="store_true", help="with --update: run nothing, rewrite the docs from the JSON results"
    )
    ap.add_argument("--row", help=argparse.SUPPRESS)  # child mode: one row, JSON on stdout
    ap.add_argument("--gallery", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.row:
        res = run_row(args.row, args.gallery, args.seed, args.teeth_per_pair)
        print(json.dumps(res))
        return 0

    keys = args.only or ([r.key for r in ROWS] + list(SPECIAL))
    unknown = [k for k in keys if k not in ROW_BY_KEY and k not in SPECIAL]
    if unknown:
        ap.error(f"unknown row(s) {', '.join(unknown)}; choose from {', '.join([r.key for r in ROWS] + list(SPECIAL))}")
    previous = {}
    if args.update is not None:
        if not args.update.is_file():
            ap.error(f"--update {args.update}: no such file (write one with --json)")
        previous = {r["key"]: r for r in json.loads(args.update.read_text())}
        args.json = args.json or args.update
    if args.docs_only:
        if not previous:
            ap.error("--docs-only needs --update RESULTS.json")
        keys = []
    results = []
    for key in keys:
        print(f"[{time.strftime('%H:%M:%S')}] {key} ...", file=sys.stderr, flush=True)
        res = run_child(key, args)
        print(
            f"    {res.get('status')}: {res.get('reason', '')[:200]}  "
            f"(total {(res.get('timings') or {}).get('total', float('nan')):.2f} s)",
            file=sys.stderr,
            flush=True,
        )
        results.append(res)
    if previous:
        fresh = {r["key"]: r for r in results}
        order = [r.key for r in ROWS] + list(SPECIAL)
        merged = {**previous, **fresh}
        results = [merged[k] for k in order if k in merged]
    rows = table_rows(results)
    print_table(rows)
    cmp = comparison(results)
    if cmp:
        print(
            f"\nFig. 13 sliding area: ours {_fmt(cmp['ours'], 0)} mm² vs mortise-and-tenon "
            f"{_fmt(cmp['mortise_tenon'], 0)} mm² (ratio {_fmt(cmp['ratio'])}; paper 14.7 / 3.1 = 4.74)"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    if not args.no_docs:
        write_docs(results, rows, args.docs, argv)
        print(f"\nwrote {args.docs / 'table1.md'} and {args.docs / 'gallery.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
