"""Designs stay identical across a refactor: design a fixed set of small jobs into a folder, compare two folders.

Each job runs `coordasm design` (or `coordasm demo`) in a fresh interpreter on this checkout's code and writes
DIR/JOB/ (design.json, assembly.step) plus DIR/JOB/run.json (exit code, wall seconds).  Two folders compare
equal for a job when the exit codes match, design.json is equal apart from timings, versions and paths
(exact, floats included; a refused job: the same one-line reason) and the part volumes read back from assembly.step agree to 1e-9 relative.
Run:  .venv/bin/python bench/compare_designs.py run OUT [--only box3,sphere6]
      .venv/bin/python bench/compare_designs.py compare BASE OUT
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "tests" / "data" / "meshes"

# job name -> `coordasm` arguments (without --out)
JOBS: dict[str, list[str]] = {
    "sphere6_octa": ["design", "sphere", "--preset", "octa6"],
    "box3": ["design", "box", "--parts", "3"],
    "bunny_demo": ["demo"],
    "sphere_clearance": ["design", "sphere", "--preset", "octa6", "--clearance", "0.2"],
    # issue 10 item 6: clearance with rounds, against the plain and clearance-only designs
    "sphere6": ["design", "sphere", "--parts", "6"],
    "sphere6_clearance": ["design", "sphere", "--parts", "6", "--clearance", "0.2"],
    "sphere6_clearance_fillet": ["design", "sphere", "--parts", "6", "--clearance", "0.2", "--fillet", "1"],
    "joint_l_cnc3": ["design", "joint_l", "--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2"],
    "bowl_planar3": ["design", "bowl", "--preset", "planar3", "--teeth-per-pair", "8"],
    "post4_held": ["design", "joint_post4_held"],
    "spot_mesh": ["design", str(MESHES / "spot.obj"), "--units", "cm", "--mesh-faces", "1500", "--parts", "3"],
    "bunny6k_mesh": [
        "design",
        str(MESHES / "stanford-bunny-6k.obj"),
        "--mesh-faces",
        "1500",
        "--parts",
        "3",
        "--allow-thin",
    ],
}
CNC3 = ["--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2"]
# the gallery joints in cnc3 (R 3, C 0.2), as bench/gallery_joints.py designs them
for _joint in (
    "l",
    "t",
    "splice",
    "corner",
    "post2",
    "post4_held",
    "post4_two_heights",
    "cross4_flat",
    "node4",
    "post120",
    "cabinet",
):
    JOBS[f"g_{_joint}"] = ["design", f"joint_{_joint}", *CNC3]
# record keys that differ between two identical runs or two checkouts
IGNORED_KEYS = {"timings", "load_time", "seconds", "versions", "written"}
VOLUME_RTOL = 1e-9


def run_jobs(out: Path, only: list[str]) -> None:
    """Design each job into OUT/JOB in its own interpreter (so no cache carries over between jobs)."""
    for name in only:
        job_dir = out / name
        if job_dir.is_dir():  # this script's own folder: a stale or older design there would be compared
            shutil.rmtree(job_dir)
        job_dir.mkdir(parents=True)
        argv = JOBS[name] + ["--out", str(job_dir)]
        code = f"from core.cli import main; raise SystemExit(main({argv!r}))"
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-c", code],
            cwd=ROOT,
            env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())},
            capture_output=True,
            text=True,
        )
        seconds = time.perf_counter() - t0
        (job_dir / "run.json").write_text(
            json.dumps({"rc": proc.returncode, "seconds": seconds, "argv": argv, "root": str(ROOT)})
        )
        (job_dir / "stderr.txt").write_text(proc.stderr)
        print(f"{name:18s} rc {proc.returncode}  {seconds:7.1f} s", flush=True)


def _normalized(x, job_dir: str, root: str):
    """The record without timings, versions and written paths; the job's folder and the checkout it
    ran from replaced by <OUT> and <ROOT> (input meshes are read from the checkout)."""
    if isinstance(x, dict):
        return {k: _normalized(v, job_dir, root) for k, v in x.items() if k not in IGNORED_KEYS}
    if isinstance(x, list):
        return [_normalized(v, job_dir, root) for v in x]
    if isinstance(x, str):
        return x.replace(job_dir, "<OUT>").replace(root, "<ROOT>")
    return x


def first_difference(a, b, path: str = "") -> str | None:
    """The JSON path of the first place where a and b differ (None when equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{path}/{k} (only in {'base' if k in a else 'new'})"
            d = first_difference(a[k], b[k], f"{path}/{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path} (length {len(a)} vs {len(b)})"
        for i, (u, v) in enumerate(zip(a, b)):
            d = first_difference(u, v, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{path} ({a!r:.40} vs {b!r:.40})"


def step_volumes(step: Path) -> list[float]:
    """Volumes (mm^3) of the solids in an exported assembly, read back from the file."""
    import build123d as bd

    return [s.volume for s in bd.import_step(str(step)).solids()]


def compare_job(base: Path, new: Path) -> str | None:
    """The first difference between two runs of one job (None when they are identical)."""
    runs = [json.loads((d / "run.json").read_text()) for d in (base, new)]
    if runs[0]["rc"] != runs[1]["rc"]:
        return f"exit code {runs[0]['rc']} vs {runs[1]['rc']}"
    recs = [d / "design.json" for d in (base, new)]
    if recs[0].is_file() != recs[1].is_file():
        return "design.json written by one run only"
    if not recs[0].is_file():  # a refused job: its one-line reason must be the same
        errs = [
            _normalized((d / "stderr.txt").read_text(), str(d), run["root"]).strip().splitlines()[-1:]
            for d, run in zip((base, new), runs)
        ]
        return None if errs[0] == errs[1] else f"stderr {errs[0]!r:.60} vs {errs[1]!r:.60}"
    a, b = (_normalized(json.loads(r.read_text()), str(r.parent), run["root"]) for r, run in zip(recs, runs))
    diff = first_difference(a, b)
    if diff:
        return diff
    steps = [d / "assembly.step" for d in (base, new)]
    if steps[0].is_file():
        va, vb = step_volumes(steps[0]), step_volumes(steps[1])
        if len(va) != len(vb):
            return f"assembly.step solids {len(va)} vs {len(vb)}"
        for i, (u, v) in enumerate(zip(va, vb)):
            if abs(u - v) > VOLUME_RTOL * max(abs(u), abs(v)):
                return f"part {i + 1} volume {u!r} vs {v!r}"
    return None


def compare(base: Path, new: Path) -> int:
    """Print the table job / equal? / first difference; 0 when every job in both folders is identical."""
    names = [n for n in JOBS if (base / n / "run.json").is_file() and (new / n / "run.json").is_file()]
    missing = [n for n in JOBS if n not in names]
    print(f"{'job':18s} {'equal?':7s} first difference")
    bad = 0
    for name in names:
        diff = compare_job(base / name, new / name)
        bad += diff is not None
        print(f"{name:18s} {'yes' if diff is None else 'NO':7s} {diff or '-'}")
    if missing:
        print(f"not in both folders: {', '.join(missing)}")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="design the jobs into OUT")
    r.add_argument("out", type=Path)
    r.add_argument("--only", default=",".join(JOBS), help="comma-separated job names")
    c = sub.add_parser("compare", help="compare two folders written by run")
    c.add_argument("base", type=Path)
    c.add_argument("new", type=Path)
    args = ap.parse_args()
    if args.cmd == "run":
        only = [n for n in args.only.split(",") if n]
        unknown = [n for n in only if n not in JOBS]
        if unknown:
            ap.error(f"unknown job(s) {', '.join(unknown)}; known: {', '.join(JOBS)}")
        run_jobs(args.out, only)
        return 0
    return compare(args.base, args.new)


if __name__ == "__main__":
    raise SystemExit(main())
