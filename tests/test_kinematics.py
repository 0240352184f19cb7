"""Algorithm 1 on point contacts (no B-rep): verdicts, reasons, certificates, invariance, properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from core.kinematics.contact_set import PointContacts
from core.kinematics.lp import OPEN_THRESHOLD, SLACK, gordan_certificate, numerical_rank, sliding_lock_test
from core.kinematics.matrix import contact_matrix
from core.kinematics.motion import analyze


def box_faces(lo, hi, inward: bool, skip=()):
    """Contacts on the faces of the box [lo, hi] (corners), normals pointing into the box if inward."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pos, nrm = [], []
    for ax in range(3):
        for side, val in ((-1, lo[ax]), (1, hi[ax])):
            if (ax, side) in skip:
                continue
            n = np.zeros(3)
            n[ax] = -side if inward else side
            o1, o2 = [a for a in range(3) if a != ax]
            for a in (lo[o1], hi[o1]):
                for b in (lo[o2], hi[o2]):
                    p = np.zeros(3)
                    p[ax], p[o1], p[o2] = val, a, b
                    pos.append(p)
                    nrm.append(n)
    return np.array(pos), np.array(nrm)


def peg_in_blind_hole():
    """Part 1: a square peg [-1,1]^2 x [0,2] in a blind hole of part 2 (open at the top)."""
    pos, nrm = box_faces((-1, -1, 0), (1, 1, 2), inward=True, skip=[(2, 1)])
    return PointContacts(pos, nrm, [0] * len(pos), [1] * len(pos))


def round_peg(n_samples: int = 16):
    """A round peg: side contacts sampled on a cylinder, plus the bottom disc."""
    ang = np.linspace(0, 2 * np.pi, n_samples, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)])
    pos = np.vstack([ring, ring + [0, 0, 2], ring])
    nrm = np.vstack([-ring, -ring, np.tile([0, 0, 1.0], (n_samples, 1))])
    return PointContacts(pos, nrm, [0] * len(pos), [1] * len(pos))


def random_rotation(rng) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_square_peg_unique_motion_along_axis():
    r = analyze(peg_in_blind_hole(), 2, directions=[[0, 0, 1], [0, 0, -1]])
    assert r.unique_coordinate_motion and r.unique and r.coordinate and r.matches_directions
    assert r.dof == 1
    t = r.motion[0]
    assert np.allclose(t[:3] / np.linalg.norm(t[:3]), [0, 0, 1], atol=1e-8) and np.allclose(t[3:], 0, atol=1e-8)
    counts = r.contact_counts()
    assert counts["blocking"] == 0 and counts["separating"] == 4 and counts["sliding"] == 16
    assert r.certificate["found"]


def test_round_peg_turns_so_not_unique():
    r = analyze(round_peg(), 2)
    assert not r.unique and r.dof == 2
    esc = r.escaping_motion[0]
    assert np.linalg.norm(esc[3:]) > 0  # the second motion turns the peg


def test_box_cut_by_a_plane_has_six_dof():
    pos = np.array([(x, y, 0.0) for x in (0, 3) for y in (0, 2)])
    r = analyze(PointContacts(pos, [(0, 0, 1)] * 4, [0] * 4, [1] * 4), 2)
    assert not r.unique_coordinate_motion and r.dof == 6 and "not unique" in r.reason


def test_closed_box_is_deadlocked_with_certificate():
    pos, nrm = box_faces((-1, -1, -1), (1, 1, 1), inward=True)
    r = analyze(PointContacts(pos, nrm, [0] * len(pos), [1] * len(pos)), 2)
    assert r.deadlock and r.dof == 0 and not r.unique_coordinate_motion
    assert r.certificate["found"]
    assert r.reason.startswith("deadlock")


def test_drawer_in_closed_slot_has_no_separating_contact():
    # walls on x and z only: it slides along y both ways, nothing opens
    pos, nrm = box_faces((-1, -2, -1), (1, 2, 1), inward=True, skip=[(1, -1), (1, 1)])
    r = analyze(PointContacts(pos, nrm, [0] * len(pos), [1] * len(pos)), 2)
    assert not r.deadlock and not r.unique and r.dof == 1
    assert "no separating contact" in r.reason


def test_sequential_stack_is_not_unique():
    base = np.array([(x, y, 0.0) for x in (0, 1) for y in (0, 1)])
    pos = np.vstack([base, base + [0, 0, 1]])
    c = PointContacts(pos, [(0, 0, 1)] * 8, [1] * 4 + [0] * 4, [2] * 4 + [1] * 4)
    r = analyze(c, 3)
    assert not r.unique and r.dof == 12


def test_one_part_alone_is_unique_but_not_coordinate():
    # parts 2 and 3 glued by a closed box of contacts (deadlocked together); part 1 is a peg in part 3
    pos, nrm = box_faces((-1, -1, -1), (1, 1, 1), inward=True)
    glue = PointContacts(pos * 5 + [20, 0, 0], nrm, [1] * len(pos), [2] * len(pos))
    peg = peg_in_blind_hole()
    peg = PointContacts(peg.positions, peg.normals, [0] * len(peg), [2] * len(peg))
    r = analyze(PointContacts.concatenate([glue, peg]), 3)
    assert r.unique and not r.coordinate and not r.unique_coordinate_motion
    assert "only part 1 moves" in r.reason


def test_requested_directions_that_are_blocked():
    r = analyze(peg_in_blind_hole(), 2, directions=[[1, 0, 0], [0, 0, 0.5]])
    assert r.unique and not r.matches_directions and not r.unique_coordinate_motion
    assert "does not match" in r.reason and "blocked by" in r.reason
    assert r.requested_classification.counts()["blocking"] > 0


def test_walls_tilted_by_round_off_keep_the_verdict():
    c = peg_in_blind_hole()
    rng = np.random.default_rng(3)
    tilted = PointContacts(
        c.positions + rng.normal(scale=1e-10, size=c.positions.shape),
        c.normals + rng.normal(scale=1e-10, size=c.normals.shape),
        c.part_i,
        c.part_j,
    )
    r = analyze(tilted, 2, directions=[[0, 0, 1], [0, 0, 0.1]])
    assert r.unique_coordinate_motion, r.reason


@pytest.mark.parametrize("scale,offset", [(1e-3, 0.0), (1e3, 0.0), (1.0, 1e4 * 4), (1e-3, 1e4 * 4e-3)])
def test_invariance_scale_translation_rotation(scale, offset):
    rng = np.random.default_rng(7)
    rot = random_rotation(rng)
    for contacts, k, dirs, unique in (
        (peg_in_blind_hole(), 2, [[0, 0, 1], [0, 0, -1]], True),
        (round_peg(), 2, None, False),
    ):
        moved = contacts.transformed(rot, translation=rng.normal(size=3) * offset, scale=scale)
        d = None if dirs is None else np.asarray(dirs, float) @ rot.T
        ref = analyze(contacts, k, directions=dirs)
        got = analyze(moved, k, directions=d)
        assert (got.unique_coordinate_motion, got.unique, got.dof) == (
            ref.unique_coordinate_motion,
            ref.unique,
            ref.dof,
        )
        assert got.unique_coordinate_motion == unique


def test_sliding_lock_test_on_peg_walls():
    c = peg_in_blind_hole()
    cm = contact_matrix(c, 2)
    walls = np.abs(c.normals[:, 2]) < 0.5
    valid, ratio = sliding_lock_test(cm.rows[walls])
    assert valid and ratio > 0.1
    # two opposite walls only: the peg can slide along the other axis
    two = walls & (np.abs(c.normals[:, 0]) > 0.5)
    assert not sliding_lock_test(cm.rows[two])[0]


contact_sets = st.integers(min_value=0, max_value=2**31 - 1).map(np.random.default_rng)


def _random_contacts(rng, k: int, m: int) -> PointContacts:
    pi = rng.integers(0, k, size=m)
    pj = (pi + rng.integers(1, k, size=m)) % k
    return PointContacts(rng.normal(size=(m, 3)) * 10, rng.normal(size=(m, 3)), pi, pj)


@settings(max_examples=40, deadline=None)
@given(rng=contact_sets, k=st.integers(2, 4), m=st.integers(1, 60))
def test_property_lp_verdict_agrees_with_certificate(rng, k, m):
    c = _random_contacts(rng, k, m)
    r = analyze(c, k)
    rows = contact_matrix(c, k).rows
    cert = gordan_certificate(rows)
    full_rank = numerical_rank(rows) == rows.shape[1]
    if r.deadlock:  # the LP never claims deadlock without an independent proof
        assert cert.found and full_rank
    if cert.found and full_rank and SLACK * cert.opening_bound < OPEN_THRESHOLD:
        # slack can open no row past the threshold (|b.Y| <= slack |lambda|_1): the LP must agree
        assert r.deadlock
    assert 0 <= r.dof <= 6 * (k - 1)
    assert r.deadlock == (r.dof == 0)


@settings(max_examples=25, deadline=None)
@given(rng=contact_sets, k=st.integers(2, 3), m=st.integers(1, 40), scale=st.sampled_from([1e-3, 1.0, 1e3]))
def test_property_invariance_under_rigid_motion_and_scale(rng, k, m, scale):
    c = _random_contacts(rng, k, m)
    moved = c.transformed(random_rotation(rng), translation=rng.normal(size=3) * 1e4 * scale, scale=scale)
    a, b = analyze(c, k), analyze(moved, k)
    assert (a.deadlock, a.unique, a.dof) == (b.deadlock, b.unique, b.dof)
