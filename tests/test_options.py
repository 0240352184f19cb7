"""The design options' one validation (core.api_args): the same refusal from the CLI and the API, the
deprecated max_faces alias, unknown options refused, enums from strings, and LoadedShape's triangles.

No test here designs anything: the refusals come before any geometry work, and where an accepted option
must reach the pipeline, core.pipeline.design_with is replaced by a recorder."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import core
from core import api_args, pipeline
from core.api_args import Mode, Stage
from core.errors import InputError
from tests.cli_run import run_cli


class Reached(InputError):
    """Raised by the recorder in place of the design work."""


@pytest.fixture
def recorded(monkeypatch):
    """The DesignOptions that reach core.pipeline.design_with (the steps are not run)."""
    seen: list[api_args.DesignOptions] = []

    def recorder(shape, opts, *args, **kwargs):
        seen.append(opts)
        raise Reached("options reached the pipeline")

    monkeypatch.setattr(pipeline, "design_with", recorder)
    return seen


@pytest.mark.parametrize("value", [0, 13, -1])
def test_cli_and_api_give_the_same_refusal(capsys, tmp_path, value):
    with pytest.raises(InputError) as api:
        core.design("box", parts=3, teeth_per_pair=value)
    rc, out, err = run_cli(
        capsys, *["design", "box", "--parts", "3", "--teeth-per-pair", str(value), "--out", str(tmp_path)]
    )
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0] == f"coordasm design: error: {api.value}"
    # the kinematic stage refuses with the same words (one set of bounds)
    from core.kinematic_design.kinematic import design_kinematic

    with pytest.raises(InputError) as kin:
        design_kinematic("not reached", "tetra4", teeth_per_pair=value)
    assert str(kin.value) == str(api.value)
    assert str(api.value) == (
        f"--teeth-per-pair must be a whole number from 1 to 12 (teeth per neighbouring pair), got {value!r}"
    )


def test_bounds_accept_their_ends(recorded):
    for value in (api_args.TEETH_PER_PAIR_MIN, api_args.TEETH_PER_PAIR_MAX, 4.0):
        with pytest.raises(Reached):
            core.design("box", parts=3, teeth_per_pair=value)
    assert [o.teeth_per_pair for o in recorded] == [1, 12, 4]


def test_api_max_faces_alias_warns_and_maps(recorded):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(Reached):
            core.design("box", parts=3, max_faces=5)
    assert [w.category for w in caught] == [DeprecationWarning]
    assert "max_faces is deprecated; use teeth_per_pair" in str(caught[0].message)
    assert recorded[0].teeth_per_pair == 5
    with pytest.raises(InputError, match="give teeth_per_pair only"):
        core.design("box", parts=3, max_faces=5, teeth_per_pair=4)


def test_cli_max_faces_alias_warns_in_one_line(capsys, tmp_path, recorded):
    rc, _, err = run_cli(capsys, *["design", "box", "--parts", "3", "--max-faces", "4", "--out", str(tmp_path / "a")])
    assert rc == 2  # the recorder's InputError
    assert err.splitlines()[0] == "coordasm design: --max-faces is deprecated; use --teeth-per-pair"
    assert recorded[-1].teeth_per_pair == 4
    rc, _, err = run_cli(capsys, *["design", "box", "--parts", "3", "--out", str(tmp_path / "b")])
    assert "deprecated" not in err and recorded[-1].teeth_per_pair == api_args.DEFAULT_TEETH_PER_PAIR
    rc, _, err = run_cli(
        capsys,
        *["design", "box", "--parts", "3", "--max-faces", "4", "--teeth-per-pair", "4", "--out", str(tmp_path / "c")],
    )
    assert rc == 2 and err.strip().splitlines()[-1].endswith("--max-faces is its deprecated old name")


def test_unknown_or_renamed_option_is_refused_not_dropped():
    with pytest.raises(InputError, match=r"unknown option\(s\) 'teeth_per_par' \(did you mean 'teeth_per_pair'\?\)"):
        core.design("box", parts=3, teeth_per_par=3)
    with pytest.raises(InputError, match="'clearence'"):
        core.design("box", parts=3, clearence=0.2)
    from core.explore.run import _design_options

    with pytest.raises(InputError, match="'fillett'"):
        _design_options(None, None, None, None, 0.0, {"fillett": 1.0})
    assert _design_options(None, None, None, None, 0.0, {"fillet": 1.0}) == {"fillet": 1.0}


def test_enums_from_strings_and_refusals(recorded):
    with pytest.raises(Reached):
        core.design("box", parts=3, stage="kinematic", mode="de")
    with pytest.raises(Reached):
        core.design("box", parts=3, stage=Stage.FULL, mode=Mode.FAST)
    assert [(o.stage, o.mode) for o in recorded] == [(Stage.KINEMATIC, Mode.DE), (Stage.FULL, Mode.FAST)]
    with pytest.raises(InputError, match=r"^--mode 'slow' is unknown; use one of fast, de$"):
        core.design("box", parts=3, mode="slow")
    with pytest.raises(InputError, match=r"^--stage 'parts' is unknown; use one of kinematic, full$"):
        core.design("box", parts=3, stage="parts")


def test_mesh_faces_bound_is_the_mesh_loaders():
    from core.io.mesh import MIN_MESH_FACES

    with pytest.raises(InputError, match=f"--mesh-faces must be a whole number >= {MIN_MESH_FACES}"):
        core.design("box", parts=3, mesh_faces=MIN_MESH_FACES - 1)
    assert api_args.mesh_faces_value(None) is None and api_args.mesh_faces_value(MIN_MESH_FACES) == MIN_MESH_FACES


def _icosphere_obj(path: Path, radius: float = 20.0) -> Path:
    """An icosahedron subdivided once (80 triangles, outward), radius mm, as an OBJ file."""
    t = (1 + 5**0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t)]
    v += [(0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2)]
    f += [(10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5)]
    f += [(2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    mid: dict[tuple[int, int], int] = {}

    def middle(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in mid:
            m = verts[a] + verts[b]
            verts.append(m / np.linalg.norm(m))
            mid[key] = len(verts) - 1
        return mid[key]

    faces = []
    for a, b, c in f:
        ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
        faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    lines = [f"v {x * radius} {y * radius} {z * radius}" for x, y, z in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_loaded_shape_carries_the_mesh_triangles(tmp_path):
    from core.io.shape_input import load_shape

    loaded = load_shape(str(_icosphere_obj(tmp_path / "ball.obj")), mesh_faces=None)
    assert loaded.info["kind"] == "mesh" and loaded.triangles is not None and loaded.full_triangles is not None
    v, f = loaded.triangles
    assert v.shape == (42, 3) and f.shape == (80, 3)
    assert len(f) == loaded.info["faces"] == len(loaded.solid.faces())  # one B-rep face per triangle
    assert len(loaded.full_triangles[1]) == 80  # nothing simplified: the full mesh is the same surface
    assert "triangles" not in loaded.info  # info stays JSON
    # independent check: the triangles' area (numpy cross products) is the solid's (OCCT)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    assert area == pytest.approx(loaded.solid.area, rel=1e-9)
    builtin = load_shape("box")
    assert builtin.triangles is None and builtin.full_triangles is None and builtin.info["kind"] == "builtin"
