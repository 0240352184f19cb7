"""Built-in analytic shapes: each builds one valid closed solid with the expected genus."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from core.shapes import (
    BUILTIN_DIRECTIONS,
    BUILTIN_GENUS,
    BUILTIN_SHAPES,
    builtin_directions,
    builtin_shape,
    double_torus,
    pumpkin,
)

TABLE1_SHAPES = [
    "sphere",
    "torus",
    "bowl",
    "double_torus",
    "genus4",
    "vase",
    "house",
    "teddy",
    "pumpkin",
    "joint_corner3",
    "joint_cross4",
    "joint_post4",
    "joint_tetra4",
]


def _genus(solid) -> float:
    """Genus from the Euler characteristic of the welded tessellation (chi = 2 - 2g for one closed surface)."""
    verts, tris = solid.tessellate(0.5, 0.3)
    mesh = trimesh.Trimesh(np.array([tuple(v) for v in verts]), np.array(tris), process=True)
    mesh.merge_vertices()
    return (2 - mesh.euler_number) / 2


@pytest.fixture(scope="module")
def built():
    return {name: builtin_shape(name) for name in TABLE1_SHAPES}


def test_registry_has_table1_shapes():
    for name in TABLE1_SHAPES:
        assert name in BUILTIN_SHAPES
        assert name in BUILTIN_GENUS


@pytest.mark.parametrize("name", TABLE1_SHAPES)
def test_shape_is_one_valid_solid(built, name):
    s = built[name]
    assert s.is_valid
    assert len(s.solids()) == 1
    assert len(s.shells()) == 1, "one closed outer shell, no voids"
    assert s.volume > 1e4  # mm^3; every shape is around 100 mm across
    assert len(s.faces()) <= 30, "keep face counts modest for fast booleans"
    diag = (s.bounding_box().max - s.bounding_box().min).length
    assert 80.0 < diag < 300.0


@pytest.mark.parametrize("name", TABLE1_SHAPES)
def test_genus(built, name):
    assert _genus(built[name]) == BUILTIN_GENUS[name]


def test_origin_inside_where_expected(built):
    # the reference sphere goes near the origin: it must be material there (torus and bowl excepted)
    for name in [
        "sphere",
        "double_torus",
        "genus4",
        "vase",
        "house",
        "teddy",
        "pumpkin",
        "joint_corner3",
        "joint_cross4",
        "joint_post4",
        "joint_tetra4",
    ]:
        assert built[name].is_inside((0, 0, 0)), name


def test_joint_directions_point_along_beams(built):
    for name, dirs in BUILTIN_DIRECTIONS.items():
        s = built[name]
        assert builtin_directions(name) == [tuple(d) for d in dirs]
        for d in dirs:
            u = np.asarray(d, float) / np.linalg.norm(d)
            # a point 80 mm out along each beam axis is inside the beam
            assert s.is_inside(tuple(80.0 * u)), (name, d)
    assert not built["joint_corner3"].is_inside((60.0, 60.0, 0.0))  # between two beams: empty
    assert builtin_directions("sphere") is None


def test_unknown_names_and_bad_parameters():
    with pytest.raises(KeyError, match="unknown built-in shape"):
        builtin_shape("teapot")
    with pytest.raises(KeyError):
        builtin_directions("teapot")
    with pytest.raises(ValueError, match="overlap"):
        double_torus(spacing=200.0)
    with pytest.raises(ValueError):
        pumpkin(lobes=2)


def test_mortise_tenon_bowl_tiles_and_comes_apart():
    """The Fig. 13 baseline: three sectors, one tenon per joint, unique coordinate motion radially out."""
    from core.verifier import verify
    from core.shapes import bowl, mortise_tenon_bowl

    parts, dirs = mortise_tenon_bowl(parts=3)
    assert len(parts) == 3 and all(p.is_valid and len(p.solids()) == 1 for p in parts)
    assert sum(p.volume for p in parts) == pytest.approx(bowl().volume, rel=1e-6)
    for a in range(3):
        for b in range(a + 1, 3):
            common = parts[a] & parts[b]
            assert common is None or common.volume < 1e-6 * bowl().volume
    report = verify(parts, directions=dirs)
    assert report.unique_coordinate_motion, report.reason
    sliding = sum(r["area"] for r in report.extra["regions"] if r["class"] == "sliding")
    # per joint: two 14 x 15 mm and two 5 x 15 mm tenon walls
    assert sliding == pytest.approx(3 * (2 * 14 * 15 + 2 * 5 * 15), rel=1e-6)
    with pytest.raises(ValueError):
        mortise_tenon_bowl(parts=2)
