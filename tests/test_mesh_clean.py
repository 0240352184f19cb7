"""Sliver triangles removed before the B-rep conversion (core.io.mesh_clean), and the grid broad phase of the
crossing test (core.geometry.box_pairs) against brute force (issue 11 item 2: meshes of 10k-1M triangles)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from core.io.mesh import mesh_to_solid, prepare_full_mesh, read_mesh, repair_mesh, MeshReport, signed_volume
from core.io.mesh_clean import height_tolerance, remove_slivers, sliver_mask
from core.geometry.box_pairs import box_pairs
from core.io.mesh_simplify import closed_manifold_defect

DATA = Path(__file__).resolve().parent / "data" / "meshes"


def _heights(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Each triangle's height over its longest edge, from the law of cosines (no cross product)."""
    t = v[f]
    e = np.sort(np.linalg.norm(t - np.roll(t, -1, axis=1), axis=2), axis=1)
    a, b, c = e[:, 0], e[:, 1], e[:, 2]
    cos_a = np.clip((b * b + c * c - a * a) / (2 * b * c), -1, 1)  # angle opposite the shortest edge
    return b * np.sqrt(1 - cos_a**2)


def _split(v: np.ndarray, f: np.ndarray, a: int, b: int, p: np.ndarray, cap: bool) -> tuple[np.ndarray, np.ndarray]:
    """Add vertex p on edge a-b (triangles (a, b, c), (b, a, d)).  cap=False splits both triangles;
    cap=True splits (a, b, c) only and closes the surface with the triangle (p, a, b) lying on the edge."""
    new = len(v)
    out = []
    for t in f.tolist():
        k = t.index(a) if a in t else -1
        if k >= 0 and t[(k + 1) % 3] == b:  # (a, b, c)
            c = t[(k + 2) % 3]
            out += [[a, new, c], [new, b, c]]
        elif k >= 0 and t[(k + 2) % 3] == b and not cap:  # (b, a, d)
            d = t[(k + 1) % 3]
            out += [[b, new, d], [new, a, d]]
        else:
            out.append(t)
    if cap:
        out.append([new, a, b])
    return np.vstack([v, p]), np.asarray(out, dtype=np.int64)


def _with_slivers() -> tuple[np.ndarray, np.ndarray]:
    """An icosphere (r 30 mm, 1280 triangles) with two needles and one cap made by hand: a vertex 1e-8 of
    the edge from one end of an edge (both triangles split: two needles), and one 1e-9 mm off the middle of
    another edge that closes its side with a flat triangle (p, a, b) (a cap)."""
    m = trimesh.creation.icosphere(3, radius=30.0)
    v, f = np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)
    a, b = (int(x) for x in f[100][:2])
    v, f = _split(v, f, a, b, v[a] + 1e-8 * (v[b] - v[a]), cap=False)
    a, b = (int(x) for x in f[900][:2])
    mid = 0.5 * (v[a] + v[b])
    v, f = _split(v, f, a, b, mid + 1e-9 * mid / np.linalg.norm(mid), cap=True)
    return v, f


def test_needles_and_caps_are_removed_and_the_brep_converts():
    v, f = _with_slivers()
    tol = height_tolerance(v, f)
    assert closed_manifold_defect(f) is None
    assert np.sum(_heights(v, f) < tol) == 3  # two needles, one cap (independent height formula)
    assert np.array_equal(sliver_mask(v, f, tol), _heights(v, f) < np.maximum(tol, 1e-4 * _longest(v, f)))
    v2, f2, rep = remove_slivers(v, f, tol)
    assert rep.slivers == 3 and rep.left == 0 and rep.collapsed >= 1 and rep.flipped >= 1
    assert closed_manifold_defect(f2) is None
    assert _heights(v2, f2).min() > tol
    # the edits move the surface by at most the slivers' heights: the volume stays (relative 1e-9)
    assert abs(signed_volume(v2, f2) - signed_volume(v, f)) <= 1e-9 * signed_volume(v, f)
    solid = mesh_to_solid(v2, f2)  # raises when OCCT drops a triangle
    assert len(solid.faces()) == len(f2) and abs(solid.volume - signed_volume(v2, f2)) <= 1e-6 * solid.volume


def _longest(v, f):
    t = v[f]
    return np.linalg.norm(t - np.roll(t, -1, axis=1), axis=2).max(axis=1)


def test_decimated_subdivided_mesh_converts_after_cleaning(tmp_path):
    """spot subdivided once (23k triangles, flat 4-triangle patches) and decimated to 4,000: quadric
    collapse leaves tens of slivers there (edges of 1e-8 mm), on which OCCT's conversion fails."""
    v, f = read_mesh(str(DATA / "spot.obj"))
    v, f = repair_mesh(v * 100.0, f, MeshReport("spot", "mm", 100.0))
    v, f = trimesh.remesh.subdivide(v, f)
    path = tmp_path / "spot_23k.stl"
    trimesh.Trimesh(v, f, process=False).export(str(path))
    m = prepare_full_mesh(str(path), mesh_faces=4000)
    first = m.report.simplify_attempts[0]
    assert first["method"] == "fast-simplification" and "refused" not in first and m.report.decimated
    assert first["slivers"]["found"] >= 10 and first["faces"] == len(m.faces)
    assert not sliver_mask(m.vertices, m.faces, height_tolerance(m.vertices, m.faces)).any()
    assert closed_manifold_defect(m.faces) is None
    solid = mesh_to_solid(m.vertices, m.faces)
    assert len(solid.faces()) == len(m.faces)
    assert abs(solid.volume - signed_volume(m.vertices, m.faces)) <= 1e-6 * solid.volume


def test_grid_pairs_equal_brute_force():
    """Small triangles, a few long needles and one big facet (boxes over many cells): every meeting pair
    exactly once, as the O(n^2) box test finds them."""
    rng = np.random.default_rng(5)
    c = rng.uniform(0, 50, size=(600, 3))
    tri = c[:, None, :] + rng.normal(scale=1.0, size=(600, 3, 3))
    tri[:5] = c[:5, None, :] + rng.normal(scale=25.0, size=(5, 3, 3))
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    got = np.concatenate([np.stack(p, axis=1) for p in box_pairs(lo, hi, chunk=5000)])
    got = np.sort(got, axis=1)
    assert len(np.unique(got, axis=0)) == len(got)  # no pair twice
    meet = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=2)
    i, j = np.nonzero(np.triu(meet, 1))
    assert {tuple(p) for p in got.tolist()} == set(zip(i.tolist(), j.tolist()))
