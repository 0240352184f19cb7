"""core.realize.polyhedra.halfspace_vertices keeps its answers (the cones of a realization and of its
thin-rule rebuild are asked again): a kept answer is the fresh one, handed out as a copy."""

from __future__ import annotations

import itertools

import numpy as np

from core.realize import polyhedra
from core.realize.polyhedra import halfspace_vertices


def _cube_halfspaces(h: float) -> tuple[np.ndarray, np.ndarray]:
    # |x|, |y|, |z| <= h, the normals scaled by 2 so the unit rows differ from the input
    return 2 * np.vstack([np.eye(3), -np.eye(3)]), np.full(6, 2 * h)


def test_kept_vertices_are_the_fresh_ones_and_not_shared():
    a, b = _cube_halfspaces(1.5)
    polyhedra._vertices.clear()
    first = halfspace_vertices(a, b)
    assert len(polyhedra._vertices) == 1
    # by hand: the 8 corners (+-1.5, +-1.5, +-1.5), unit normals, offsets 1.5
    corners = {c for c in itertools.product((-1.5, 1.5), repeat=3)}
    assert {tuple(np.round(p, 12)) for p in first[0]} == corners and len(first[0]) == 8
    assert np.array_equal(first[1], np.vstack([np.eye(3), -np.eye(3)])) and np.array_equal(first[2], np.full(6, 1.5))
    first[0][:] = 0.0  # a caller that changes its copy does not change the kept answer
    again = halfspace_vertices(a.copy(), b.copy())
    fresh = polyhedra._halfspace_vertices(a / 2, b / 2)
    assert len(polyhedra._vertices) == 1
    for x, y in zip(again, fresh):
        assert np.array_equal(x, y)


def test_the_kept_answers_are_bounded():
    polyhedra._vertices.clear()
    for k in range(polyhedra._VERTICES_KEPT + 5):
        halfspace_vertices(*_cube_halfspaces(1.0 + k))
    assert len(polyhedra._vertices) == polyhedra._VERTICES_KEPT
    kept = {key[1] for key in polyhedra._vertices}
    assert _cube_halfspaces(1.0)[1].tobytes() not in kept  # the oldest went first
    assert _cube_halfspaces(1.0 + polyhedra._VERTICES_KEPT + 4)[1].tobytes() in kept
