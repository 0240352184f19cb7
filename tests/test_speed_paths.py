"""The faster paths give the answers of the slow ones: the overlap mesh screen with a clearance, the
first-pair mating test, and the batched face samples of the cnc3 checker (small shapes, lengths in mm)."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.BRepTools import BRepTools

from core.contacts import overlap
from core.fabrication import probes
from core.geometry.topology import raw_faces
from core.realize.gaps import mate, mating_gaps


def _pocket_and_tenon(tenon_corner: float, shift: float = 0.0) -> tuple[bd.Part, bd.Part]:
    """A block with a 20 x 12 pocket whose vertical corners are rounds of radius 3 (concave), and a
    tenon 0.2 mm smaller all round (convex rounds of tenon_corner), moved `shift` along x."""
    block = bd.Box(40, 30, 10)
    pocket = bd.Pos(0, 0, 2) * bd.Box(20, 12, 6)
    pocket = pocket.fillet(3.0, pocket.edges().filter_by(bd.Axis.Z))
    tenon = bd.Pos(shift, 0, 2.5) * bd.Box(19.6, 11.6, 5)
    tenon = tenon.fillet(tenon_corner, tenon.edges().filter_by(bd.Axis.Z))
    return block - pocket, tenon


def _count_booleans(monkeypatch) -> list[int]:
    calls = [0]
    exact = overlap._common_volume

    def counted(*args):
        calls[0] += 1
        return exact(*args)

    monkeypatch.setattr(overlap, "_common_volume", counted)
    return calls


def test_overlap_screen_passes_clearance_rounds_without_a_boolean(monkeypatch):
    block, tenon = _pocket_and_tenon(2.8)
    calls = _count_booleans(monkeypatch)
    assert overlap.overlap_volumes([block, tenon], 1e-6, gap=0.2) == []
    assert calls[0] == 0  # the screen, finer than half the gap, decided
    # the same parts without the gap hint: the coarse screen's chords reach the tenon, the boolean decides
    assert overlap.overlap_volumes([block, tenon], 1e-6) == []


def test_overlap_screen_still_finds_a_real_overlap_of_rounded_parts():
    block, tenon = _pocket_and_tenon(2.8, shift=0.5)  # 0.3 mm into the pocket's end wall
    exact = (block & tenon).volume  # build123d's own boolean, apart from overlap.py's
    found = overlap.overlap_volumes([block, tenon], 1e-6, gap=0.2)
    assert len(found) == 1 and found[0][:2] == (0, 1)
    assert math.isclose(found[0][2], exact, rel_tol=1e-6)
    assert exact > 0.3 * 5 * 5  # at least the flat end of the wall (5 mm high, >= 5 mm wide)


def _with_stale_meshes(part: bd.Part) -> bd.Part:
    """The part meshed finely, then its cylinders alone re-meshed coarsely: the planes keep edge nodes
    their round neighbours no longer have, so the meshes on the part do not close (as the lock-mitre
    cabinet's nominal parts came to the verification)."""
    BRepMesh_IncrementalMesh(part.wrapped, 0.001, False, 0.1, False)
    for face in part.faces().filter_by(bd.GeomType.CYLINDER):
        BRepTools.Clean_s(face.wrapped)
        BRepMesh_IncrementalMesh(face.wrapped, 0.05, False, 0.5, False)
    return part


def test_overlap_screen_meshes_a_copy_when_the_parts_meshes_do_not_close(monkeypatch):
    block, tenon = _pocket_and_tenon(2.8)
    block = _with_stale_meshes(block)
    assert overlap._closed_mesh(block.wrapped, np.zeros(3), 0.05) is None  # the open mesh on the part
    calls = _count_booleans(monkeypatch)
    assert overlap.overlap_volumes([block, tenon], 1e-6, gap=0.2) == []
    assert calls[0] == 0  # the fresh mesh of the copy closed, the screen decided
    # the part's own meshes are left as they were (later checks sample on them)
    assert overlap._closed_mesh(block.wrapped, np.zeros(3), 0.05) is None


def test_overlap_screen_on_a_fresh_copy_still_finds_a_real_overlap():
    block, tenon = _pocket_and_tenon(2.8, shift=0.5)
    exact = (block & tenon).volume
    found = overlap.overlap_volumes([_with_stale_meshes(block), tenon], 1e-6, gap=0.2)
    assert len(found) == 1 and found[0][:2] == (0, 1)
    assert math.isclose(found[0][2], exact, rel_tol=1e-6) and exact > 0.3 * 5 * 5


def test_mate_is_whether_mating_gaps_finds_any():
    a = bd.Box(10, 10, 10)
    touching = bd.Pos(10, 0, 0) * bd.Box(10, 10, 10)
    apart = bd.Pos(11, 0, 0) * bd.Box(10, 10, 10)
    for b, max_gap in ((touching, 0.0), (apart, 0.0), (apart, 1.0), (apart, 0.5)):
        assert mate(a, b, max_gap, 1e-6) == bool(mating_gaps(a, b, max_gap, 1e-6))
    assert mate(a, touching, 0.0, 1e-6) and not mate(a, apart, 0.5, 1e-6) and mate(a, apart, 1.0, 1e-6)


def _reference_samples(face, spacing: float, max_samples: int = 150, pull: float = 0.02) -> np.ndarray:
    """face_samples' candidate (u, v) points written one triangle and one vertex at a time."""
    uv, xyz, tris = probes._uv_triangles(face)
    edge = np.max(np.linalg.norm(xyz[tris] - xyz[np.roll(tris, 1, axis=1)], axis=2), axis=1)
    area = 0.5 * np.linalg.norm(np.cross(xyz[tris[:, 1]] - xyz[tris[:, 0]], xyz[tris[:, 2]] - xyz[tris[:, 0]]), axis=1)
    h = max(spacing, math.sqrt(2.0 * area.sum() / max_samples))
    pts = []
    for t, L in zip(tris, edge):
        n = max(1, min(int(math.ceil(L / h)), 30))
        for i in range(n):
            for j in range(n - i):
                bary = [((i + 1 / 3) / n, (j + 1 / 3) / n)] + (
                    [((i + 2 / 3) / n, (j + 2 / 3) / n)] if i + j <= n - 2 else []
                )
                for b1, b2 in bary:
                    pts.append((1 - b1 - b2) * uv[t[0]] + b1 * uv[t[1]] + b2 * uv[t[2]])
    first: dict[int, np.ndarray] = {}
    for t in tris:
        for k in t:
            first.setdefault(int(k), t)
    pts += [uv[k] + pull * (uv[t].mean(axis=0) - uv[k]) for k, t in first.items()]
    pts = np.array(pts)
    return pts[np.linspace(0, len(pts) - 1, max_samples).astype(int)] if len(pts) > max_samples else pts


def test_face_samples_are_the_per_triangle_points():
    block, _ = _pocket_and_tenon(2.8)
    probes.mesh_shape(block.wrapped, 0.3)
    checked = 0
    for face in raw_faces(block):
        ref = _reference_samples(face, 2.0)
        got = probes.face_samples(face, 2.0)
        # face_samples keeps the points its face's classifier puts inside: all of these are
        assert got.uv.shape == ref.shape and np.allclose(got.uv, ref, rtol=0, atol=1e-12)
        checked += 1
    assert checked >= 10
