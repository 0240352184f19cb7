"""The cnc3 checker's probes (core.fabrication.probes) against brute force, on a part with planar and
cylindrical faces (a block with a round pocket, a hole and a slot):
* RayCaster: every ray tried on every face with OCCT's line intersector, no box or plane screening, the
  nearest positive hit inside a face kept; rays in the axis directions and oblique ones, from outside and
  from inside, scattered over the block and in small bundles (the caster screens faces by the bundle's box);
* face_samples: the same samples when every candidate point goes through the face's 2D classifier, also on
  the faces whose straight boundary lets it skip the classifier."""

from __future__ import annotations

import build123d as bd
import numpy as np
from OCP.IntCurvesFace import IntCurvesFace_Intersector
from OCP.TopAbs import TopAbs_ON
from OCP.gp import gp_Dir, gp_Lin, gp_Pnt

from core.fabrication import probes
from core.fabrication.probes import RayCaster
from core.geometry.topology import raw_faces

LENGTH = 400.0
TOL = 1e-7


def _part() -> bd.Part:
    block = bd.Box(60, 40, 30)
    pocket = bd.Pos(-10, 0, 10) * bd.Cylinder(8, 12)
    hole = bd.Pos(15, 5, 0) * bd.Cylinder(4, 40)
    slot = bd.Pos(0, -15, -10) * bd.Box(20, 12, 12)
    return block - pocket - hole - slot


def _brute_force(faces, origin: np.ndarray, d: np.ndarray) -> tuple[float, int] | None:
    line = gp_Lin(gp_Pnt(*origin.tolist()), gp_Dir(*d.tolist()))
    best = None
    for k, f in enumerate(faces):
        ix = IntCurvesFace_Intersector(f, TOL)
        ix.Perform(line, 0.0, LENGTH)
        for i in range(1, ix.NbPnt() + 1):
            w = ix.WParameter(i)
            if w >= 0 and ix.State(i) != TopAbs_ON and (best is None or w < best[0]):
                best = (w, k)
    return best


def test_hits_match_brute_force_on_every_face():
    faces = raw_faces(_part())
    caster = RayCaster(faces, LENGTH, TOL)
    rng = np.random.default_rng(7)
    directions = [np.array(v, dtype=float) for v in ([0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0])]
    directions += [v / np.linalg.norm(v) for v in rng.normal(size=(4, 3))]
    # origins inside the block's box (in material, in the pocket, the hole, the slot) and outside it
    origins = np.vstack([rng.uniform([-35, -25, -20], [35, 25, 20], size=(60, 3)), [[-10, 0, 12], [15, 5, 0]]])
    hits, misses = 0, 0
    for d in directions:
        got = list(caster.hits(origins, d))
        assert len(got) == len(origins)
        for o, g in zip(origins, got):
            want = _brute_force(faces, o, d)
            if want is None:
                assert g is None
                misses += 1
                continue
            assert g is not None
            assert abs(g[0] - want[0]) < 1e-9
            # the same face, or another one the ray meets at the same distance (an edge between them)
            assert g[1] == want[1] or abs(_brute_force([faces[g[1]]], o, d)[0] - want[0]) < 1e-9
            hits += 1
    assert hits > 100 and misses > 50  # both kinds of answers were tried


def test_hits_of_a_small_bundle_match_brute_force():
    """Rays from a small patch, as a face's samples are: the caster screens out the faces whose boxes miss
    the box the bundle sweeps, and still finds the brute force's nearest hit of every ray."""
    faces = raw_faces(_part())
    caster = RayCaster(faces, LENGTH, TOL)
    rng = np.random.default_rng(11)
    patches = [([-14, -4, 9], [-6, 4, 11]), ([12, 2, -20], [18, 8, 20]), ([-8, -18, -16], [8, -12, -5])]
    directions = [np.array(v, dtype=float) for v in ([0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1, 0], [1, 1, 1])]
    screened = 0
    for lo, hi in patches:
        origins = rng.uniform(lo, hi, size=(25, 3))
        for d in directions:
            d = d / np.linalg.norm(d)
            screened += int(np.sum(~caster._swept(origins, d)))
            for o, g in zip(origins, caster.hits(origins, d)):
                want = _brute_force(faces, o, d)
                assert (g is None) == (want is None)
                if want is not None:
                    assert abs(g[0] - want[0]) < 1e-9
                    assert g[1] == want[1] or abs(_brute_force([faces[g[1]]], o, d)[0] - want[0]) < 1e-9
    assert screened > 0  # the screen left faces out: the test saw it at work


def test_hits_stop_early_and_handle_no_rays():
    faces = raw_faces(_part())
    caster = RayCaster(faces, LENGTH, TOL)
    assert list(caster.hits(np.zeros((0, 3)), np.array([0.0, 0.0, 1.0]))) == []
    # a lazy caller takes the first answer only: from below the block, up into its bottom face
    first = next(caster.hits(np.array([[20.0, -15.0, -40.0], [0.0, 0.0, 0.0]]), np.array([0.0, 0.0, 1.0])))
    assert first is not None and abs(first[0] - 25.0) < 1e-9


def test_face_samples_without_the_classifier_are_the_classified_ones(monkeypatch):
    part = _part()
    probes.mesh_shape(part.wrapped, 0.6)
    faces = raw_faces(part)
    straight = [probes.straight_boundary(f) for f in faces]
    # the pocket's floor, the slot's walls, the cylinders are polygons in (u, v); the top with its round
    # pocket and hole is not
    assert 0 < sum(straight) < len(faces)
    fast = [probes.face_samples(f, 3.0) for f in faces]
    monkeypatch.setattr(probes, "straight_boundary", lambda face: False)
    for f, got in zip(faces, fast):
        want = probes.face_samples(f, 3.0)
        for name in ("points", "normals", "uv", "interior"):
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name))


def test_straight_boundary_tells_arcs_from_lines():
    assert probes.straight_boundary(bd.Rectangle(20, 10).faces()[0].wrapped)
    assert not probes.straight_boundary(bd.Circle(5).faces()[0].wrapped)
    assert not probes.straight_boundary((bd.Rectangle(20, 10) - bd.Circle(3)).faces()[0].wrapped)
