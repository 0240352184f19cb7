"""The gallery joints end to end in cnc3, as a user runs them: `coordasm design JOINT --process cnc3
--tool-radius 3 --clearance 0.2 --out DIR` in a fresh interpreter (imports, design, verification, the
cuttability check, export), on this checkout and optionally on a baseline checkout in the same run.

Per joint and checkout: the medians over --runs of the child process's CPU seconds (user + system: the
steady number on a shared machine) and wall seconds; the runs of the two checkouts alternate, so both see
the same load.  Target (issue 10 item 6): every joint <= 10 s end to end.
Run:  .venv/bin/python bench/bench_joint_speed.py [--runs 3] [--only joint_l,joint_t] [--baseline-dir DIR]
      [--extra="--min-thickness 6"]
(DIR: another checkout, e.g. `git archive main | tar -x -C /tmp/main`; it runs with this venv.  --extra: more
`coordasm design` flags for both checkouts, e.g. the tau the cabinet needed before its keys were sized by the
tool, so both build the same parts.)
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
from gallery_joints import JOINTS as GALLERY  # noqa: E402  (one list of gallery joints)

JOINTS = GALLERY
CNC3 = ["--process", "cnc3", "--tool-radius", "3", "--clearance", "0.2"]
TARGET_S = 10.0


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def entry_point(root: Path) -> tuple[str, str]:
    """(module, function) of the `coordasm` command as root's pyproject.toml names it (what the installed
    script runs: core.cli:main, or core.cli:console, which leaves without the interpreter's teardown)."""
    with open(root / "pyproject.toml", "rb") as fh:
        module, func = tomllib.load(fh)["project"]["scripts"]["coordasm"].split(":")
    return module, func


def compile_checkout(root: Path) -> None:
    """Byte-compile root's package once, as an installed one is: the timed runs keep PYTHONDONTWRITEBYTECODE
    (no run writes into a checkout), and a checkout without fresh .pyc files (a `git archive` copy, or
    sources changed since) would otherwise compile core again in every run (0.3-0.5 s CPU)."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(root / "core")], check=True)


def run_once(root: Path, joint: str, extra: list[str]) -> tuple[float, float, int]:
    """(CPU s, wall s, exit code) of one `coordasm design` of the joint (with the extra flags) with root's code,
    run through root's entry point as the installed script runs it."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["design", joint, *CNC3, *extra, "--out", str(Path(tmp) / "out")]
        module, func = entry_point(root)
        code = f"import sys; sys.argv = ['coordasm', *{argv!r}]; from {module} import {func}; sys.exit({func}())"
        c0, w0 = _children_cpu(), time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-c", code],
            cwd=root,
            env={
                "PYTHONPATH": str(root),
                "PATH": "/usr/bin:/bin",
                "HOME": str(Path.home()),
                "PYTHONDONTWRITEBYTECODE": "1",
            },
            capture_output=True,
        )
        return _children_cpu() - c0, time.perf_counter() - w0, proc.returncode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default=",".join(JOINTS), help="comma list of joint names")
    ap.add_argument("--baseline-dir", type=Path, default=None, help="another checkout, timed in the same run")
    ap.add_argument("--extra", default="", help="more `coordasm design` flags for both checkouts")
    args = ap.parse_args(argv)
    extra = args.extra.split()
    roots = {"this": ROOT} | ({"base": args.baseline_dir.resolve()} if args.baseline_dir else {})
    for root in roots.values():
        compile_checkout(root)
    print(
        f"coordasm design JOINT {' '.join(CNC3 + extra)}: medians of {args.runs} run(s), seconds (CPU: user + system)"
    )
    head = f"{'joint':24s}" + "".join(f" {k + ' cpu':>9s} {k + ' wall':>10s}" for k in roots)
    print(head + (f" {'cpu ratio':>9s}" if len(roots) > 1 else "") + f"  <= {TARGET_S:g} s cpu  exit codes")
    for joint in [j for j in args.only.split(",") if j]:
        samples: dict[str, list[tuple[float, float, int]]] = {k: [] for k in roots}
        for _ in range(args.runs):
            for k, root in roots.items():  # alternate the checkouts: both see the same load
                samples[k].append(run_once(root, joint, extra))
        med = {k: (statistics.median(s[0] for s in v), statistics.median(s[1] for s in v)) for k, v in samples.items()}
        line = f"{joint:24s}" + "".join(f" {med[k][0]:9.2f} {med[k][1]:10.2f}" for k in roots)
        if len(roots) > 1:
            line += f" {med['this'][0] / med['base'][0]:9.2f}"
        codes = {k: sorted({s[2] for s in v}) for k, v in samples.items()}
        line += f"  {'yes' if med['this'][0] <= TARGET_S else 'NO':>11s}  {codes}"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
