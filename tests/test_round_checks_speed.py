"""The cheaper checks of rounded parts (issue 10 item 6): the coarse-grid pairs of long triangles, the
plane screen of the crossing test and the remembered mass properties give the verdicts and numbers of
their plain formulations (brute force, a signed-distance crossing test, OCCT's mass pass)."""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps

from core.geometry import box_pairs as bp
from core.geometry.mass import mass_properties, volume
from core.geometry.self_intersection import self_intersecting_pairs
from core.geometry.tessellation import part_meshes
from core.realize.tiling import mesh_self_crossings, self_interference


def _needle_boxes(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Boxes of a fine mesh plus needles 20-2000 times longer (fillet strips, several grid levels)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(0, 100, (n, 3))
    s = rng.exponential(0.5, (n, 3))
    long = rng.random(n) < 0.12
    s[long, rng.integers(0, 3, long.sum())] *= rng.uniform(20, 2000, long.sum())
    return c - s, c + s


def test_long_triangles_give_every_meeting_pair_once_in_the_brute_force_order():
    for seed, chunk in ((0, 400_000), (1, 3000), (2, 700)):
        lo, hi = _needle_boxes(seed, 900)
        got = np.concatenate([np.stack(p, axis=1) for p in bp.box_pairs(lo, hi, chunk)])
        meet = np.all((lo[:, None] <= hi[None]) & (lo[None] <= hi[:, None]), axis=2)
        i, j = np.nonzero(np.triu(meet, 1))
        assert len(got) == len(i)  # each pair once
        assert {tuple(p) for p in np.sort(got, axis=1).tolist()} == set(zip(i.tolist(), j.tolist()))
        # the long triangles' pairs: as the brute-force mask pass gives them (crossings keep their order)
        size = float(np.median((hi - lo).max(axis=1)))
        cell = max(bp.CELL_FACTOR * size, float((hi.max(0) - lo.min(0)).max()) / 1024.0)
        _, ext = bp._cover(lo, hi, lo.min(axis=0), cell)
        big = ext.prod(axis=1) > bp.MAX_CELLS
        assert big.sum() > 30
        want = [p for p in bp.masked_box_pairs(lo, hi, big, chunk) if len(p[0])]
        have = [p for p in bp._long_pairs(lo, hi, lo.min(axis=0), cell, big, chunk) if len(p[0])]
        assert len(want) == len(have)
        for (a, b), (c, d) in zip(want, have):
            assert np.array_equal(a, c) and np.array_equal(b, d)


def _reference_crossings(tri: np.ndarray) -> set[tuple[int, int]]:
    """Pairs of triangles (no shared corners) where an edge of one passes through the other's interior,
    by signed distances to the plane and sub-triangle areas (not Moeller-Trumbore)."""
    n = len(tri)
    i, j = np.triu_indices(n, 1)
    out = set()
    for a_idx, b_idx in ((i, j), (j, i)):
        a, b = tri[a_idx], tri[b_idx]
        nb = np.cross(b[:, 1] - b[:, 0], b[:, 2] - b[:, 0])
        area2 = np.linalg.norm(nb, axis=1)
        for k in range(3):
            p, q = a[:, k], a[:, (k + 1) % 3]
            dp = np.einsum("ij,ij->i", p - b[:, 0], nb)
            dq = np.einsum("ij,ij->i", q - b[:, 0], nb)
            cross = dp * dq < 0
            t = dp / np.where(cross, dp - dq, 1.0)
            x = p + t[:, None] * (q - p)
            parts = [
                np.einsum("ij,ij->i", np.cross(b[:, (m + 1) % 3] - x, b[:, (m + 2) % 3] - x), nb) / area2**2
                for m in range(3)
            ]
            inside = np.all(np.stack(parts) > 1e-6, axis=0)
            for u, v in zip(a_idx[cross & inside].tolist(), b_idx[cross & inside].tolist()):
                out.add((min(u, v), max(u, v)))
    return out


def test_crossing_pairs_equal_an_independent_test_on_triangle_soups():
    rng = np.random.default_rng(5)
    for _ in range(3):
        c = rng.uniform(0, 20, (400, 1, 3))
        tri = c + rng.normal(0, 1.5, (400, 3, 3))
        tri[:30] = c[:30] + rng.normal(0, 12.0, (30, 3, 3))  # long ones: coarser grid levels
        got = self_intersecting_pairs(tri.reshape(-1, 3), np.arange(1200).reshape(-1, 3))
        assert len(got) > 50
        assert {tuple(sorted(p)) for p in got.tolist()} == _reference_crossings(tri)


def test_rounded_part_passes_the_screen_and_two_overlapping_solids_fail_it():
    rounded = bd.Solid(bd.fillet(bd.Box(30, 20, 10).edges(), 2).wrapped)
    crossed = bd.Compound([bd.Box(30, 20, 10), bd.Box(30, 20, 10).moved(bd.Location((8, 6, 4)))])
    good, bad = part_meshes([rounded, crossed])
    assert mesh_self_crossings(good)["crossing_pairs"] == 0
    assert mesh_self_crossings(bad)["crossing_pairs"] > 0
    # and the exact test the screen hands a suspect to agrees: the overlap is real
    assert not self_interference(crossed)["ok"]
    assert self_interference(rounded)["ok"]


def test_mass_properties_are_occt_s_and_follow_the_shape():
    part = bd.Solid(bd.fillet(bd.Box(30, 20, 10).edges().group_by(bd.Axis.Z)[-1], 3).wrapped)
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(part.wrapped, props)
    assert volume(part) == props.Mass() == part.volume
    assert volume(bd.Solid(part.wrapped)) == part.volume  # another wrapper of the same shape: remembered
    precise = GProp_GProps()
    BRepGProp.VolumeProperties_s(part.wrapped, precise, 1e-9)
    assert mass_properties(part, 1e-9)[0] == precise.Mass()
    moved = part.moved(bd.Location((5, 0, 0)))
    assert np.allclose(np.subtract(mass_properties(moved)[1], mass_properties(part)[1]), (5, 0, 0))
    topo = part.wrapped
    before = mass_properties(topo)[1]
    topo.Move(bd.Location((0, 7, 0)).wrapped)  # in place: the entry kept a copy, so this is a new shape
    assert np.allclose(np.subtract(mass_properties(topo)[1], before), (0, 7, 0))
