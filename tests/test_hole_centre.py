"""A cone centre in a ring's hole (docs/design.md section 7, "A cone centre in the hole"): the torus of
Table 1 (major radius 50, minor 22) with tetra4's directions.  The crossing angles are measured by brute
force on the torus's own parametrisation (not the project's tessellation or mesh split), the sphere's
radius and the faces that miss the ring are worked out by hand."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from core.errors import InputError
from core.kinematic_design.presets import preset_directions
from core.model.cones import cone_partition
from core.model.shape_probe import ShapeProbe
from core.model.sphere import in_hole, reference_sphere
from core.shapes import torus

R_MAJOR, R_MINOR = 50.0, 22.0
TETRA = preset_directions("tetra4")


def _surface(n: int = 480) -> tuple[np.ndarray, np.ndarray]:
    """Points and outward unit normals of the torus on an n x n grid of its angles (phi around z, psi
    around the tube)."""
    phi, psi = np.meshgrid(np.linspace(0, 2 * np.pi, n, endpoint=False), np.linspace(0, 2 * np.pi, n, endpoint=False))
    normal = np.stack([np.cos(psi) * np.cos(phi), np.cos(psi) * np.sin(phi), np.sin(psi)], axis=-1).reshape(-1, 3)
    core_pt = np.stack([R_MAJOR * np.cos(phi), R_MAJOR * np.sin(phi), 0 * phi], axis=-1).reshape(-1, 3)
    return core_pt + R_MINOR * normal, normal


def _min_crossing_deg(centre) -> float:
    """The smallest angle (deg; 90 = square) at which a cone face of tetra4 around `centre` meets the
    torus: over the surface points within 0.45 mm of a face (the two cells beside it the nearest)."""
    pts, nrm = _surface()
    score = (pts - centre) @ TETRA.T  # a point lies in the cell of its largest score
    best = np.inf
    for i, j in itertools.combinations(range(4), 2):
        n = (TETRA[i] - TETRA[j]) / np.linalg.norm(TETRA[i] - TETRA[j])
        others = np.delete(score, [i, j], axis=1).max(axis=1)
        on = (np.abs((pts - centre) @ n) < 0.45) & (np.minimum(score[:, i], score[:, j]) > others)
        if on.any():
            best = min(best, float(np.degrees(np.arccos(np.abs(nrm[on] @ n)).min())))
    return best


def _triple_rays(centre) -> list[np.ndarray]:
    """Points (mm) along the four rays from `centre` where three tetra4 cells meet (along -d_i, by hand)."""
    t = np.linspace(0.0, 150.0, 3001)[:, None]
    return [centre - t * d for d in TETRA]


def _in_torus(p: np.ndarray) -> np.ndarray:
    return (np.hypot(p[:, 0], p[:, 1]) - R_MAJOR) ** 2 + p[:, 2] ** 2 < R_MINOR**2


def test_cones_around_the_hole_have_no_triple_line_in_the_ring_and_cross_it_at_35_deg_or_more():
    hole, rule = np.zeros(3), np.array([26.88, -42.13, 0.0])  # the sphere rule's centre lies in the tube
    assert not any(_in_torus(r).any() for r in _triple_rays(hole))
    assert all(_in_torus(r[:1]).all() for r in _triple_rays(rule))  # every triple line starts in the tube
    # a tilted face (normal (0, 1, 1) / sqrt 2) through the hole meets the tube's top at 45 deg (by hand)
    # and its upper inner side at about 38 deg; the vertical faces x = +-y miss the ring (test below)
    assert 35.0 <= _min_crossing_deg(hole) <= 45.0


@pytest.fixture(scope="module")
def probe() -> ShapeProbe:
    return ShapeProbe.from_any(torus())


def test_a_sphere_in_the_hole_is_accepted_and_one_outside_the_box_is_refused(probe):
    assert in_hole(probe, probe.centroid)
    s = reference_sphere(probe, [0.0, 0.0, 0.0])
    assert s.radius == pytest.approx(0.5 * (R_MAJOR - R_MINOR), rel=2e-3)  # half the way to the inner wall
    with pytest.raises(InputError, match="touches it"):
        reference_sphere(probe, [0.0, 0.0, 0.0], 30.0)
    for outside in ([100.0, 0.0, 0.0], [0.0, 0.0, 30.0]):
        with pytest.raises(InputError, match="lies outside the shape") as err:
            reference_sphere(probe, outside)
        assert "\n" not in str(err.value)
    assert not in_hole(probe, [R_MAJOR, 0.0, 0.0])  # in the tube: an ordinary centre


def test_cone_face_contacts_of_a_hole_centre_lie_in_the_material(probe):
    from core.kinematic_design.teeth import DesignContext, model_contacts
    from core.model.interface import InterfaceModel, PairInterface

    sphere = reference_sphere(probe, [0.0, 0.0, 0.0])
    part = cone_partition(TETRA, sphere.center)
    ctx = DesignContext(probe, part, sphere, tau=4.17)
    assert ctx.centre_in_hole
    model = InterfaceModel(TETRA, sphere, [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs])
    c = model_contacts(ctx, model)
    assert len(c.positions) and probe.contains(c.positions).all()
    # by hand: part 1 holds the quadrant x, y > 0 of the ring, 2 x > 0 > y, 3 y > 0 > x, 4 x, y < 0; the
    # faces of pairs 1-4 (around +z) and 2-3 (around -z) pass above and below it
    touching = {tuple(sorted(p)) for p in zip(np.asarray(c.part_i).tolist(), np.asarray(c.part_j).tolist())}
    assert touching == {(0, 1), (0, 2), (1, 3), (2, 3)}
