"""cnc3 against the default process, per joint; and the "clearance with rounds" path, against the plain design.

Table 1, per joint: end-to-end core.design time (wall and process CPU, medians of --runs runs) in the default
process and in cnc3 (tool radius --tool-radius, clearance --clearance in both), the ratio, the setups per
part and the time the independent cuttability check took.  Targets (issue 10): cnc3 <= 3x default and every
joint <= 10 s end to end.
Table 2: per cnc3 design, its concave corners along a tool axis (rounds with a rounded mate, free, dogbones
whose square mate fits, unmated, sharp): the dogbone evidence.
Table 3: `design sphere --parts 6 --clearance 0.2 --fillet 1` against the same design without fillet and
without clearance (target: <= 2x the plain design), with the verification time beside.

Joints: the built-in beam nodes (joint_corner3, joint_post4, joint_tetra4, with their builtin directions; at R 3
refused: their teeth keep under 2R of planar wall, docs/design.md 6.1; --tool-radius 1.4 or 1.6 fits) and
the gallery joints of members (core.joints.gallery).  The machine is shared: CPU seconds are the steadier
number (wall includes waiting for the cores).
Run:  .venv/bin/python bench/bench_cnc3_design.py [--runs 3] [--only joint_corner3,joint_l] [--no-fillet-table]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from core.joints.gallery import GALLERY  # noqa: E402
from core.pipeline import DesignFailed  # noqa: E402
from core.shapes import builtin_directions  # noqa: E402

BEAM_NODES = ["joint_corner3", "joint_post4", "joint_tetra4"]


def _design(name: str, **options):
    import core

    if name in GALLERY:
        return core.design(GALLERY[name](), **options)
    return core.design(name, directions=builtin_directions(name), **options)


def timed(name: str, runs: int, **options) -> dict:
    """Medians over runs of wall and CPU seconds (the process's and its forked children's); the last run's
    result facts."""
    walls, cpus, res, why = [], [], None, ""
    for _ in range(runs):
        w0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
        try:
            res = _design(name, **options)
            why = ""
        except DesignFailed as exc:
            res, why = None, str(exc)[:90]
        walls.append(time.perf_counter() - w0)
        # the forked checks' CPU too (the measured gaps, the cnc3 checker: core.side_process)
        cpus.append(time.process_time() - c0 + _children_cpu() - k0)
    out = {
        "wall": statistics.median(walls),
        "cpu": statistics.median(cpus),
        "valid": res is not None,
        "why": why,
        "result": res,
    }
    if res is not None:
        out["verify"] = res.record["timings"].get("verify", 0.0)
        if res.machining is not None:
            out["setups"] = max(len(m["setups"]) for m in res.machining.per_part)
    return out


def joint_table(names: list[str], runs: int, radius: float, clearance: float) -> None:
    print(
        f"\ncnc3 (R = {radius} mm, C = {clearance} mm) against default (C = {clearance} mm); medians of {runs} "
        "run(s), seconds"
    )
    print(
        f"{'joint':16s} {'default wall':>12s} {'cpu':>6s} {'cnc3 wall':>10s} {'cpu':>6s} {'ratio cpu':>9s} "
        f"{'setups':>6s} {'check+verify':>12s}  note"
    )
    from core.errors import InputError

    designs = {}
    for name in names:
        try:
            base = timed(name, runs, clearance=clearance)
        except InputError as exc:  # a partition beyond cones takes no clearance (nor cnc3): say so, go on
            print(f"{name:16s} not run: {exc}", flush=True)
            continue
        try:
            cnc = timed(name, runs, clearance=clearance, process="cnc3", tool_radius=radius)
        except InputError as exc:  # the tool too large for its teeth (the beam nodes at R 3): say so, go on
            print(f"{name:16s} {base['wall']:12.2f} {base['cpu']:6.2f}  cnc3 refused: {exc}", flush=True)
            continue
        ratio = cnc["cpu"] / base["cpu"] if base["cpu"] > 0 else float("nan")
        note = "" if cnc["valid"] else f"cnc3 failed: {cnc['why']}"
        if not base["valid"]:
            note += f" default failed: {base['why']}"
        print(
            f"{name:16s} {base['wall']:12.2f} {base['cpu']:6.2f} {cnc['wall']:10.2f} {cnc['cpu']:6.2f} "
            f"{ratio:9.2f} {cnc.get('setups', '-')!s:>6s} {cnc.get('verify', float('nan')):12.2f}  {note}",
            flush=True,
        )
        if cnc["valid"]:
            designs[name] = cnc["result"]
    return designs


def corner_table(designs: dict, radius: float, clearance: float) -> None:
    """The dogbone evidence: every concave corner along a tool axis of each cnc3 design, by the
    independent survey (core.fabrication.corner_mates) on the final parts."""
    from core.fabrication.corner_mates import survey_corners

    print(f"\nconcave corners along a tool axis in the cnc3 designs (R = {radius} mm, C = {clearance} mm)")
    print(f"{'joint':16s} {'rounds':>6s} {'mated':>6s} {'free':>5s} {'dogbone':>7s} {'unmated':>7s} {'sharp':>5s}")
    for name, res in designs.items():
        # res.parts: the final parts (cone cells and held nodes alike), with their machining records
        s = survey_corners(list(res.parts), res.shape, [m["setups"] for m in res.machining.per_part], radius, clearance)
        print(
            f"{name:16s} {s.rounds:6d} {s.mated:6d} {s.free:5d} {len(s.dogbones):7d} {len(s.unmated):7d} "
            f"{len(s.sharp):5d}",
            flush=True,
        )


def _children_cpu() -> float:
    """CPU seconds of finished child processes (the fillets run in forked children)."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def fillet_table(runs: int) -> None:
    print(f"\nsphere, 6 parts: clearance with rounds against the plain design; medians of {runs} run(s), seconds")
    print(
        f"{'case':30s} {'wall':>7s} {'cpu':>7s} {'child cpu':>9s} {'verify':>7s} {'x plain wall':>12s} "
        f"{'x plain cpu':>11s}"
    )
    plain = None
    for label, opts in (
        ("plain", {}),
        ("--clearance 0.2", {"clearance": 0.2}),
        ("--clearance 0.2 --fillet 1", {"clearance": 0.2, "fillet": 1.0}),
    ):
        w, c, k, v = [], [], [], []
        for _ in range(runs):
            import core

            w0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
            r = core.design("sphere", parts=6, **opts)
            w.append(time.perf_counter() - w0)
            c.append(time.process_time() - c0)
            k.append(_children_cpu() - k0)
            v.append(r.record["timings"]["verify"])
        row = (statistics.median(w), statistics.median(c), statistics.median(k), statistics.median(v))
        plain = plain or row
        # cpu ratio: this process plus its fillet children, against the plain design's
        print(
            f"{label:30s} {row[0]:7.2f} {row[1]:7.2f} {row[2]:9.2f} {row[3]:7.2f} {row[0] / plain[0]:12.2f} "
            f"{(row[1] + row[2]) / (plain[1] + plain[2]):11.2f}",
            flush=True,
        )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--tool-radius", type=float, default=3.0)
    ap.add_argument("--clearance", type=float, default=0.2)
    ap.add_argument("--only", default="", help="comma list of joint names")
    ap.add_argument("--no-fillet-table", action="store_true")
    ap.add_argument("--no-joint-table", action="store_true")
    a = ap.parse_args(argv)
    names = [n for n in a.only.split(",") if n] or BEAM_NODES + list(GALLERY)
    import build123d  # noqa: F401  (imports before the clock)

    if not a.no_joint_table:
        designs = joint_table(names, a.runs, a.tool_radius, a.clearance)
        corner_table(designs, a.tool_radius, a.clearance)
    if not a.no_fillet_table:
        fillet_table(a.runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
