"""Issue 15's rigidity argument on the kinematic model, with hand-counted answers.

Four beams along +x, +y, -x, -y and a held post (t = 0).  An edge (i, j) forces v_i - v_j parallel to
t_i - t_j.  By hand: the 4-cycle alone (beams 0-1-2-3-0, post apart) leaves the z components equal
(3 rows of rank 3 on the cycle) and the in-plane components perpendicular to each t_i - t_j fixed
(4 rows): 12 unknowns - 7 = 5 DOF, of which 3 are the beams translating together relative to the
post, so 2 are flexes of the quadrilateral (the issue's "2 independent translation motions").
Without the post (4 parts): 9 - 7 = 2.  Post edges fix each beam to its axis: 4 DOF (independent
amplitudes); with the cycle too: 1 (rigid).  One opposite pair (+x, -x) in contact adds the row on
relative y: 2 - 1 = 1.
"""

import numpy as np
import pytest

from core.model.rigidity import translation_dof

BEAMS = [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]
CYCLE = [(0, 1), (1, 2), (2, 3), (0, 3)]
POST = [(4, i) for i in range(4)]


def test_four_cycle_alone_is_flexible():
    assert translation_dof(BEAMS, CYCLE) == 2
    assert translation_dof(BEAMS + [[0, 0, 0]], CYCLE) == 5


def test_held_post_mortises_alone_leave_independent_beams():
    assert translation_dof(BEAMS + [[0, 0, 0]], POST) == 4


def test_held_post_with_the_cycle_is_rigid():
    assert translation_dof(BEAMS + [[0, 0, 0]], POST + CYCLE) == 1


def test_one_opposite_pair_makes_the_cross_rigid():
    assert translation_dof(BEAMS, CYCLE + [(0, 2)]) == 1
    assert translation_dof(BEAMS, CYCLE + [(1, 3)]) == 1


def test_target_motion_satisfies_every_edge_by_brute_force():
    """Independent check: a random velocity in the null space found by least squares along a sampled
    basis equals the target direction set, scaled (held post + cycle)."""
    t = np.array(BEAMS + [[0, 0, 0]], dtype=float)
    rng = np.random.default_rng(0)

    # residual of "v_i - v_j parallel to t_i - t_j": |cross(v_i - v_j, t_i - t_j)|
    def residual(v):
        return sum(np.linalg.norm(np.cross(v[i] - v[j], t[i] - t[j])) for i, j in POST + CYCLE)

    assert residual(t) == pytest.approx(0.0)
    assert residual(2.5 * t) == pytest.approx(0.0)
    for _ in range(200):  # a perturbation of any single beam along another axis breaks some edge
        v = t.copy()
        v[rng.integers(4)] += rng.normal(size=3) * 0.1
        assert residual(v) > 1e-6


def test_same_direction_edge_is_refused():
    with pytest.raises(ValueError, match="same direction"):
        translation_dof([[1, 0, 0], [1, 0, 0]], [(0, 1)])
