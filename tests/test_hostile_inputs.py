"""No command prints a traceback on hostile input: bad input is exit 2 with ONE line naming the problem,
a "no" is exit 1, SIGINT / SIGTERM are 130 / 143 and leave nothing behind, `--json` is strictly valid.

The table runs through core.cli.main (cheap: every case is refused before the design starts); a few runs
are subprocesses, for what only a real process shows (C++ stdout, signals).  Every `--flag` a message
names must be a real option of the command (the old hint named a `--max-hole` that does not exist).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import build123d as bd
import numpy as np
import pytest

import core
from core.cli import build_parser, main
from core.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def _commands() -> list[str]:
    return sorted(next(a for a in build_parser()._subparsers._group_actions).choices)


def _options(command: str) -> set[str]:
    parser = build_parser()
    sub = next(a for a in parser._subparsers._group_actions).choices[command]
    return {o for a in sub._actions for o in a.option_strings}


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("hostile")
    (d / "afile").write_text("x")
    (d / "dangling").symlink_to(d / "nowhere")
    (d / "busy").mkdir()
    (d / "busy" / "thesis.pdf").write_text("x")
    (d / "a_folder.step").mkdir()
    (d / "garbage.step").write_text("this is not STEP\n")
    bd.export_brep(bd.Box(1e10, 1e10, 1e10), str(d / "huge.brep"))
    bd.export_brep(bd.Box(1e-5, 1e-5, 1e-5), str(d / "tiny.brep"))
    a = bd.Box(10, 10, 10)
    b = bd.Box(10, 10, 10).moved(bd.Location((30, 0, 0)))
    a.label, b.label = "a", "b"
    bd.export_step(bd.Compound(children=[a, b]), str(d / "apart.step"))
    (d / "dict.json").write_text('{"directions": {"x": 1}}')
    return {p.name.replace(".", "_"): p for p in d.iterdir()} | {"dir": d}


# (argv with {name} for fixture files, what the one line must say)
CASES = [
    ("design sphere --parts 3 --out {afile}", "is a file, not a folder"),
    ("design sphere --parts 3 --out {afile}/x", "which is a file, not a folder"),
    ("design sphere --parts 3 --out {dangling}", "dangling symbolic link"),
    ("design sphere --parts 3 --out /proc/coordasm_out", "is not writable"),
    ("design sphere --parts 3 --out {busy}", "no CoordAsm design.json"),
    ("design sphere --parts 1000 --out {dir}/o", "at most 20 parts"),
    ("design sphere --parts 3 --out {dir}/o --explode inf", "finite positive distance"),
    ("design sphere --parts 3 --out {dir}/o --explode nan", "finite positive distance"),
    ("design sphere --parts 3 --out {dir}/o --explode -5", "finite positive distance"),
    ("design {huge_brep} --parts 3 --out {dir}/o", "handles 0.01 to 1e+08 mm"),
    ("design {tiny_brep} --parts 3 --out {dir}/o", "handles 0.01 to 1e+08 mm"),
    ("design {garbage_step} --parts 3 --out {dir}/o", "no shape found in it (damaged"),
    ("verify {garbage_step}", "no shape found in it (damaged"),
    ("design {a_folder_step} --parts 3 --out {dir}/o", "is a folder, not a shape file"),
    ("verify {a_folder_step} {apart_step}", "is a folder"),
    ("design sphere --directions {dict_json} --out {dir}/o", "three numbers"),
    ("design sphere --directions {busy} --out {dir}/o", "is a folder, not a directions file"),
    ("design sphere --parts 3 --clearance abc --out {dir}/o", "invalid float value"),
    ("design sphere --parts 3 --out {dir}/o --no-such-flag", "unrecognized arguments"),
    ("design", "required"),
    ("frobnicate", "invalid choice"),
    ("", "give a command"),
    ("verify", "required"),
    ("render", "required"),
    ("stability", "required"),
    ("stability {garbage_step} --json", "no shape found in it (damaged"),
]


@pytest.mark.parametrize("argv,match", CASES, ids=[c[0][:48] for c in CASES])
def test_bad_input_is_one_line_exit_2(capsys, files, argv, match):
    args = [a.format(**files) for a in argv.split()]
    rc, out, err = _run(capsys, args)
    lines = err.strip().splitlines()
    assert rc == 2, (rc, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert match in lines[0], lines[0]
    command = args[0] if args and args[0] in _commands() else None
    if command:
        named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]+", lines[0]))
        assert named <= _options(command) | {"--help"} | set(args), named  # hints name real options
    assert not (files["dir"] / "o").exists()


def test_no_hint_names_a_missing_option():
    """Every `--flag` quoted in core's messages exists on some command (the `--max-hole` hint did not)."""
    known = set().union(*(_options(c) for c in _commands())) | {"--help"}
    named = set()
    for path in (ROOT / "core").rglob("*.py"):
        for literal in re.findall(r'"[^"\n]*"', path.read_text(encoding="utf-8")):
            named |= set(re.findall(r"(?<![\w-])--[a-z][a-z-]+", literal))
    assert named <= known, named - known


def test_api_wrong_types_raise_input_error(files):
    for kwargs in (
        {"parts": 3, "clearance": "0.2"},
        {"parts": 3, "fillet": [1]},
        {"parts": 3, "seed": 1.5},
        {"directions": {"a": 1}},
        {"directions": "up"},
        {"directions": [[1, 0], [0, 1]]},
        {"parts": "3"},
        {"parts": 3, "stage": 1},
        {"parts": 25},
    ):
        with pytest.raises(InputError):
            core.design("sphere", **kwargs)
    with pytest.raises(InputError):
        core.design(12345, parts=3)
    with pytest.raises(InputError, match="gap must be a number"):
        core.verify(str(files["apart_step"]), gap="1")
    with pytest.raises(InputError, match="directions must be"):
        core.verify(str(files["apart_step"]), directions={"a": [1, 0, 0]})


def test_huge_and_tiny_directions_are_judged_by_ratio():
    from core.pipeline import resolve_directions

    planar = np.array([[0.0, 1.0, 0.0], [-0.8660254, -0.5, 0.0], [0.8660254, -0.5, 0.0]])
    unit, _ = resolve_directions(planar)
    for s in (1e200, 1e-13):  # not "zero", and the same directions as the unit set
        d, _ = resolve_directions(planar * s)
        scale = np.linalg.norm(d[0]) / np.linalg.norm(unit[0])  # one common factor: the ratios are kept
        assert scale > 0 and np.allclose(d, scale * unit)


def test_folder_named_like_a_builtin_takes_the_builtin(tmp_path, monkeypatch):
    from core.io.shape_input import load_shape

    monkeypatch.chdir(tmp_path)
    (tmp_path / "sphere").mkdir()
    loaded = load_shape("sphere")
    solid, info = loaded.solid, loaded.info
    assert info["kind"] == "builtin" and solid.volume == pytest.approx(4 / 3 * np.pi * 50**3, rel=1e-3)
    assert info["notes"] == ["'sphere' is both a folder here and a built-in shape; took the built-in shape"]


def test_explode_bounded_by_ten_diagonals():
    from core.io.export import check_explode

    box = [bd.Box(10, 10, 10)]
    diag = box[0].bounding_box().diagonal
    check_explode(9.9 * diag, box)
    for bad in (10.1 * diag, float("inf"), float("nan"), 0.0, "5"):
        with pytest.raises(InputError):
            check_explode(bad, box)


def test_every_fillet_failed_is_a_warning_not_a_silent_valid():
    """A real fillet run that fails on every edge (radius 1000 on a 10 mm box) is counted and warned about."""
    from core.design_notes import design_warnings, fillet_outcome
    from core.realize.fillet import fillet_parts

    box = bd.Box(10, 10, 10).solids()[0]
    edges = list(range(len(box.edges())))
    _, reps = fillet_parts([box], [edges], 1000.0, time_limit=10.0, budget=20.0)
    record = {
        "realization": {
            "checks": {
                "fillet": {
                    "radius": 1000.0,
                    "per_part": [{"part": 1, **reps[0]}],
                    "filleted_edges": sum(r["filleted"] for r in reps),
                }
            }
        }
    }
    assert fillet_outcome(record) == {"radius": 1000.0, "requested_edges": 12, "filleted_edges": 0, "failed_edges": 12}
    assert design_warnings(record) == [
        "warning: every requested fillet failed (12 edges at 1000 mm): the parts "
        "have sharp edges; try a smaller --fillet"
    ]
    assert design_warnings({}) == []


# ------------------------------------------------------------------------------------------ subprocesses


def _env(systmp: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(systmp)}


def _coordasm(*args: str, env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", "import sys, core.cli as c; sys.exit(c.main())", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_json_stdout_is_strict_and_kernel_chatter_is_not_on_it(files, capfd):
    """capfd sees file descriptors 1 and 2, so the C++ reader's `**** ERR StepFile` lines are caught too."""
    rc = main(["verify", str(files["apart_step"]), "--json"])
    out, err = capfd.readouterr()
    assert rc == 1 and "Traceback" not in err, err
    report = _strict_json(out)  # parts that do not touch: null, never NaN
    assert report["unique_coordinate_motion"] is False and report["n_parts"] == 2
    rc = main(["verify", str(files["garbage_step"]), str(files["garbage_step"]), "--json"])
    out, err = capfd.readouterr()
    assert rc == 2 and out == "" and "Traceback" not in err
    # the kernel's chatter is neither in the JSON stream nor a line of its own: its first error is quoted
    (line,) = err.strip().splitlines()
    assert line.startswith("coordasm verify: error: cannot read") and "\x1b" not in line and "****" not in line
    assert "the reader said: ERR StepFile : Undefined Parsing: Line " in line, line


def _handlers_installed(pid: int) -> bool:
    """Our handlers are in once the process catches SIGTERM (Python itself only catches SIGINT)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = int(re.search(r"SigCgt:\s*([0-9a-f]+)", status).group(1), 16)
    return bool(caught >> (signal.SIGTERM - 1) & 1)


def _wait(pred, proc: subprocess.Popen, timeout: float) -> None:
    end = time.monotonic() + timeout
    while not pred():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "timed out waiting"
        time.sleep(0.005)


def _earlier_design(out: Path) -> dict[str, str]:
    out.mkdir()
    (out / "assembly.step").write_text("old parts")
    (out / "design.json").write_text(
        json.dumps({"format": "coordasm-design/1", "written": ["assembly.step", "design.json"]})
    )
    return {p.name: p.read_text() for p in out.iterdir()}


def _no_leftovers(*folders: Path) -> None:
    for f in folders:
        assert not [p for p in f.rglob(".coordasm-*")], list(f.rglob(".coordasm-*"))


def test_sigint_during_the_run_ends_quietly(tmp_path):
    systmp = tmp_path / "systmp"
    systmp.mkdir()
    out = tmp_path / "out"
    before = _earlier_design(out)
    p = _coordasm("design", "sphere", "--parts", "3", "--out", str(out), env=_env(systmp))
    _wait(lambda: _handlers_installed(p.pid), p, 60)
    time.sleep(1.0)  # into the design (loading, kinematic search)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["coordasm design: stopped by SIGINT; nothing new was written"]
    assert {q.name: q.read_text() for q in out.iterdir()} == before
    _no_leftovers(tmp_path)


def test_sigterm_during_export_leaves_the_old_design(tmp_path):
    systmp = tmp_path / "systmp"
    systmp.mkdir()
    out = tmp_path / "out"
    before = _earlier_design(out)
    p = _coordasm(
        "design",
        "sphere",
        "--parts",
        "3",
        "--out",
        str(out),
        "--formats",
        "step,iges,stl,3mf",
        "--explode",
        "50",
        env=_env(systmp),
    )

    def exporting() -> bool:  # the staging folder exists and a part file is in it
        return any(any(s.iterdir()) for s in systmp.glob(".coordasm-tmp-*"))

    _wait(exporting, p, 300)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 143, err
    assert err.strip().splitlines() == ["coordasm design: stopped by SIGTERM; nothing new was written"]
    assert {q.name: q.read_text() for q in out.iterdir()} == before
    _no_leftovers(tmp_path)
