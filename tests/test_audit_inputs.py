"""Findings of the issue 11 / issue 10 item 5 audit that the other hostile-input tests did not cover.

Each test runs the real command (in-process or as a subprocess where only a fresh interpreter shows it).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# the refusal runs in a fresh interpreter, which then says whether OCCT was ever imported
_PROBE = "import sys, core.cli as c; rc = c.main(sys.argv[1:]); print(rc, 'OCP' in sys.modules)"


@pytest.mark.parametrize(
    "extra,needle",
    [
        (["--out", "{afile}"], "is a file, not a folder"),
        (["--out", "{tmp}/o", "--explode", "inf"], "finite positive distance"),
    ],
)
@pytest.mark.parametrize("shape", [["sphere"], ["a.step", "b.step"]])
def test_bad_out_and_flags_refused_before_occt_is_imported(tmp_path, shape, extra, needle):
    """A bad --out, --explode or --formats costs a fraction of a second, for shapes and members alike
    (the member path imported build123d first: 40 s under load before the one-line refusal)."""
    (tmp_path / "afile").write_text("x")
    argv = ["design", *shape, "--parts", "3", *[a.format(afile=tmp_path / "afile", tmp=tmp_path) for a in extra]]
    if len(shape) > 1:
        argv.remove("--parts"), argv.remove("3")
    p = subprocess.run(
        [sys.executable, "-c", _PROBE, *argv],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    lines = p.stderr.strip().splitlines()
    assert p.stdout.split() == ["2", "False"], (p.stdout, p.stderr)
    assert len(lines) == 1 and needle in lines[0], lines
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("radius", [1e10, 1e-5])
def test_mesh_at_extreme_scale_refused_with_the_sizes_that_work(tmp_path, capsys, radius):
    """A closed icosphere STL at 1e10 mm was 'cannot be made a B-rep solid (StdFail_NotDone)'."""
    import trimesh

    from tests.cli_run import run_cli

    trimesh.creation.icosphere(2, radius=radius).export(str(tmp_path / "ball.stl"))
    rc, out, err = run_cli(capsys, "design", str(tmp_path / "ball.stl"), "--parts", "3", "--out", str(tmp_path / "o"))
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, err
    assert "mm across (bounding-box diagonal); CoordAsm handles 0.01 to 1e+08 mm" in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "argv,line",
    [
        (
            ["design", "sphere", "--parts", "3", "--out", "o", "--frob"],
            "coordasm design: error: unrecognized arguments: --frob (see coordasm design --help)",
        ),
        (
            ["verify", "a.step", "--frob", "3"],
            "coordasm verify: error: unrecognized arguments: --frob 3 (see coordasm verify --help)",
        ),
        (["--frob"], "coordasm: error: unrecognized arguments: --frob (see coordasm --help)"),
    ],
)
def test_unknown_option_is_named_by_its_command(capsys, argv, line):
    """The top-level parser used to answer for every command ("coordasm: error: ... see coordasm --help")."""
    from tests.cli_run import run_cli

    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2 and out == "" and err.strip().splitlines() == [line]


def test_member_without_a_name_is_called_by_its_file(tmp_path, capsys):
    """build123d writes an unnamed solid as "COMPOUND": the member is then its file's stem, in messages and
    part labels (the message said "member 1 (COMPOUND) does not touch the others")."""
    import build123d as bd

    from core.joints.design import load_member
    from tests.cli_run import run_cli

    bd.export_step(bd.Box(10, 10, 10), str(tmp_path / "left_post.step"))
    bd.export_step(bd.Box(10, 10, 10).moved(bd.Location((30, 0, 0))), str(tmp_path / "far.step"))
    named = bd.Box(10, 10, 10)
    named.label = "rail"
    bd.export_step(named, str(tmp_path / "r.step"))
    assert [load_member(tmp_path / n, 0).label for n in ("left_post.step", "r.step")] == ["left_post", "rail"]
    rc, _, err = run_cli(capsys, "design", str(tmp_path / "left_post.step"), str(tmp_path / "far.step"), "--out", "o")
    assert rc == 2 and err.strip().splitlines() == [
        "coordasm design: error: member 1 (left_post) does not touch the others (gap 20 mm); move it so that it "
        "meets them"
    ]


CORPUS = sorted((Path(__file__).resolve().parent / "data" / "meshes").glob("*.obj"))


# the corpus meshes that cannot be made closed (tests/data/meshes/README.md: flat, large holes, several
# shells); the bunny's small holes are filled, so it designs
OPEN = [m for m in CORPUS if m.stem in ("alligator", "beetle", "suzanne", "woody")]


@pytest.mark.parametrize("mesh", OPEN, ids=[p.stem for p in OPEN])
def test_stability_and_explore_never_print_a_traceback_on_the_corpus(mesh, tmp_path, capsys):
    """With tests/test_mesh_full.py (design, verify, render on every corpus mesh), every command meets the
    corpus.  Only the meshes that must be refused run here: a closed one reaches stability through verify's
    part loader (covered there) and explore through design's (a full design in a Dask worker, minutes).
    Explore refuses with the design loader's own line."""
    from core.errors import InputError
    from core.io.shape_input import load_shape
    from tests.cli_run import run_cli

    rc, out, err = run_cli(capsys, "stability", str(mesh), "--json")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    with pytest.raises(InputError) as refused:
        load_shape(str(mesh))
    rc, out, err = run_cli(capsys, "explore", str(mesh), "--parts", "3", "--budget", "1", "--out", "o")
    assert rc == 2 and err.strip().splitlines() == [f"coordasm explore: error: {' '.join(str(refused.value).split())}"]
    assert not (tmp_path / "o").exists()


def test_api_arguments_of_the_wrong_type_are_input_errors(tmp_path):
    """stability(up="x") was a ValueError, friction="a" a TypeError; design(min_thickness="1") ran a whole
    design with a string (every other number refuses one)."""
    import build123d as bd

    import core
    from core.errors import InputError

    a, b = bd.Box(10, 10, 10), bd.Box(10, 10, 10).moved(bd.Location((0, 0, 10)))
    for kwargs in ({"up": "x"}, {"up": [[0, 0], [1]]}, {"friction": "a"}, {"gap": "1"}, {"density": [1]}):
        with pytest.raises(InputError):
            core.stability([a, b], **kwargs)
    assert core.stability([a, b], directions=[(0, 0, 0), (0, 0, 1)]).holds  # the plain call still answers
    with pytest.raises(InputError, match="min_thickness must be a number"):
        core.design("sphere", parts=3, min_thickness="1")


def test_directions_from_a_pipe(tmp_path):
    """`--directions <(echo ...)` is a pipe, not a regular file: it was "does not exist"."""
    import os

    from core.errors import InputError
    from core.io.directions import read_directions

    r, w = os.pipe()
    os.write(w, b'{"directions": [[1, 0, 0], [0, 0, 0]]}')
    os.close(w)
    try:
        assert read_directions(f"/dev/fd/{r}").tolist() == [[1, 0, 0], [0, 0, 0]]
    finally:
        os.close(r)
    with pytest.raises(InputError, match="does not exist"):
        read_directions(tmp_path / "nope.json")
