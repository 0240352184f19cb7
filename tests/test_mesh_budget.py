"""The STEP's surface within the deviation budget (issue 11 item 2): the simplified copy of a mesh input
deviates at most 0.2 % of the bounding-box diagonal from the full surface, the face count being chosen
from that budget (core.io.mesh_simplify).  Every deviation here is recomputed by an independent sampler:
trimesh's area-weighted samples plus every vertex, each one's exact distance to the other surface by
trimesh.proximity (an R-tree of triangle boxes), in both directions."""

from __future__ import annotations

from pathlib import Path

import fast_simplification
import numpy as np
import pytest
import trimesh

from core.io.mesh import prepare_full_mesh
from core.io.mesh_deviation import DEVIATION_LIMIT

BUNNY = Path(__file__).resolve().parent / "data" / "meshes" / "stanford-bunny-6k.obj"  # 6,212 triangles, 0.25 mm


def _one_sided(a: trimesh.Trimesh, b: trimesh.Trimesh, seed: int) -> float:
    """Largest distance (mm) from 20k area samples and every vertex of `a` to the surface of `b`."""
    points, _ = trimesh.sample.sample_surface(a, 20_000, seed=seed)
    points = np.concatenate([points, a.vertices[np.unique(a.faces)]])
    _, dist, _ = trimesh.proximity.closest_point(b, points)
    return float(dist.max())


def _share(full: tuple[np.ndarray, np.ndarray], simplified: tuple[np.ndarray, np.ndarray]) -> float:
    """Two-sided sampled Hausdorff distance as a share of the full surface's bounding-box diagonal."""
    a = trimesh.Trimesh(*full, process=False)
    b = trimesh.Trimesh(*simplified, process=False)
    return max(_one_sided(a, b, 1), _one_sided(b, a, 2)) / float(np.linalg.norm(np.ptp(full[0], axis=0)))


@pytest.fixture(scope="module")
def bunny():
    """The 6k Stanford bunny simplified at the default face count (5,000)."""
    return prepare_full_mesh(str(BUNNY), check_self_intersection=False)


def test_the_old_fixed_count_misses_the_budget(bunny):
    """What the old code kept at 5,000 faces (quadric decimation in the file's own 0.25 mm units)
    deviates more than 0.2 %."""
    full = (bunny.full_vertices, bunny.full_faces)
    v, f = fast_simplification.simplify(full[0], full[1].astype(np.int64), target_count=5000)
    assert _share(full, (v, f)) > DEVIATION_LIMIT


def test_the_step_surface_is_within_the_budget(bunny):
    """The simplified copy (the STEP's surface) is within 0.2 % by the independent sampler, and the
    reported deviation agrees with it."""
    r = bunny.report
    assert r.decimated and len(bunny.faces) < len(bunny.full_faces)
    got = _share((bunny.full_vertices, bunny.full_faces), (bunny.vertices, bunny.faces))
    assert got <= DEVIATION_LIMIT
    assert r.deviation["share"] <= DEVIATION_LIMIT and "within 0.20 %" in r.deviation["reason"]
    assert abs(r.deviation["share"] - got) <= 0.25 * got  # two samplers of one distance


def test_the_face_count_grows_from_the_budget():
    """Asked for 1,000 faces (0.65 % off), the count grows until the surface is within 0.2 %; every
    count tried is in the report with its deviation."""
    m = prepare_full_mesh(str(BUNNY), mesh_faces=1000, check_self_intersection=False)
    tried = m.report.simplify_attempts
    assert tried[0]["target"] == 1000 and tried[0]["deviation_share"] > DEVIATION_LIMIT
    assert [a["target"] for a in tried] == sorted(a["target"] for a in tried)
    assert all("refused" in a for a in tried[:-1]) and "refused" not in tried[-1]
    assert m.report.target_faces > 1000 and m.report.target_faces == tried[-1]["target"]
    assert _share((m.full_vertices, m.full_faces), (m.vertices, m.faces)) <= DEVIATION_LIMIT


def test_units_do_not_change_the_simplification(bunny, tmp_path):
    """The same bunny 1000x larger gets the same face count and the same deviation share."""
    big = tmp_path / "bunny_big.ply"
    trimesh.Trimesh(bunny.full_vertices * 1000.0, bunny.full_faces, process=False).export(str(big))
    m = prepare_full_mesh(str(big), check_self_intersection=False)
    assert len(m.faces) == len(bunny.faces)
    assert m.report.deviation["share"] == pytest.approx(bunny.report.deviation["share"], rel=1e-3)
