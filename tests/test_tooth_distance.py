"""The closed-form point-to-prism distance against OCCT's BRepExtrema on the prism built as a B-rep."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

from core.model.interface import PairInterface, Tooth
from core.realize.polyhedra import convex_from_points
from core.realize.tooth_distance import prism_distance


def _teeth(rng):
    """Teeth of random size and place, their u axis a little off the pair plane (the prism is then sheared)."""
    for k in range(6):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        u = np.cross(n, rng.normal(size=3))
        u = u / np.linalg.norm(u) + 0.02 * k * n  # k = 0: exactly in the plane
        tooth = Tooth(rng.uniform(-20, 20, 3), u, rng.uniform(1, 6), rng.uniform(1, 6), rng.uniform(1, 8), k % 2)
        yield PairInterface(0, 1, n, [tooth]), tooth


def test_prism_distance_matches_brep_extrema():
    rng = np.random.default_rng(3)
    checked = inside = 0
    for pair, tooth in _teeth(rng):
        corners = pair.tooth_vertices(tooth)
        prism = convex_from_points(corners)
        centre = corners.mean(axis=0)
        for p in np.vstack([centre + rng.normal(scale=5.0, size=(25, 3)), centre, corners[6] + 1e-3]):
            expected = prism.distance_to(bd.Vector(*p))
            assert prism_distance(corners, p) == pytest.approx(expected, abs=1e-7)
            checked += 1
            inside += expected == 0
    assert checked == 6 * 27 and inside >= 6  # the centres at least lie inside


def test_flat_prism_distance_is_to_its_rectangle():
    corners = np.array([[0, 0, 0], [4, 0, 0], [4, 2, 0], [0, 2, 0]] * 2, dtype=float)
    assert prism_distance(corners, [1.0, 1.0, 0.0]) == pytest.approx(0.0)
    assert prism_distance(corners, [1.0, 1.0, 3.0]) == pytest.approx(3.0)
    assert prism_distance(corners, [7.0, 6.0, 0.0]) == pytest.approx(5.0)


def test_tooth_near_skips_far_prisms_without_changing_the_answer():
    from core.model.interface import InterfaceModel, ReferenceSphere
    from core.realize.context import tooth_near

    rng = np.random.default_rng(11)
    pairs = [pair for pair, _ in _teeth(rng)]
    model = InterfaceModel(np.eye(3)[[0, 1]], ReferenceSphere(np.zeros(3), 30.0), pairs, [])
    found = 0
    for p in rng.uniform(-30, 30, size=(200, 3)):
        for reach in (0.5, 3.0, 12.0):
            # brute force: every prism measured, the nearest within reach
            dist = [
                (prism_distance(pr.tooth_vertices(t), p), pi, ti)
                for pi, pr in enumerate(pairs)
                for ti, t in enumerate(pr.teeth)
            ]
            best = min((d for d in dist if d[0] <= reach), default=None)
            assert tooth_near(model, p, reach) == (None if best is None else best[1:])
            found += best is not None
    assert 20 <= found <= 550  # both answers occur
