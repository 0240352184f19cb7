"""Wider separating steps (core/realize/wide_steps.py).

Which touching steps would block is computed by hand from octa6's directions; the pumpkin's wide steps are
checked against the thin rule with an independent measure: trimesh's own area sampler and ray caster on the
stepped mesh pieces (not the project's sampler), and the steps' pieces are checked to tile the input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from core.fabrication.thickness import MAX_EXCESS, default_tau, input_thinness
from core.io.mesh_parts import manifold_of
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, SeparatingStep
from core.model.shape_probe import ShapeProbe
from core.model.sphere import reference_sphere
from core.pipeline import resolve_directions
from core.shapes import pumpkin
from core.realize import thin_steps
from core.realize.thin_prescreen import regions
from core.realize.wide_steps import _blocks, unchained, wider_plan

OCTA = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])


def _box_step(loser: int, gainer: int, p) -> SeparatingStep:
    """A step whose W is the 2 mm cube around p."""
    normals = np.vstack([np.eye(3), -np.eye(3)])
    return SeparatingStep(loser, gainer, normals, normals @ np.asarray(p, dtype=float) + 1.0)


def test_touching_steps_are_dropped_only_where_their_face_would_block():
    part = cone_partition(OCTA, [0.0, 0.0, 0.0])
    on_plane = [10.0, 0.0, -10.0]  # on Pi(+x, -z): cells 0 and 5 meet here
    a_to_y = _box_step(0, 2, on_plane)  # +x's wedge given to +y
    z_to_x = _box_step(5, 0, on_plane)  # -z's wedge given to +x
    z_to_y = _box_step(5, 2, on_plane)  # -z's wedge given to +y as well
    # by hand: n = (1, 0, 1)/sqrt 2 into +x; (t_+y - t_+x).n = -1/sqrt 2 < 0 (blocks), (t_+y - t_+y).n = 0 (slides)
    assert _blocks(part, a_to_y, z_to_x)
    assert not _blocks(part, a_to_y, z_to_y)
    assert not _blocks(part, a_to_y, _box_step(0, 4, on_plane))  # one loser: step_polytopes keeps them apart
    far = _box_step(5, 0, [-10.0, 0.0, -30.0])  # -z's cell, far from the first step
    kept = unchained(part, [a_to_y, z_to_x, z_to_y, far], 0.1)
    assert kept == [a_to_y, z_to_y, far]


def _thin_share(mesh: trimesh.Trimesh, tau: float, n: int = 3000) -> float:
    """Area share of `mesh`'s surface whose wall along the inward normal is thinner than tau (trimesh's
    sampler and ray caster)."""
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=11)
    inward = -mesh.face_normals[face]
    hits, rays, _ = mesh.ray.intersects_location(pts + 1e-6 * tau * inward, inward, multiple_hits=False)
    dist = np.full(n, np.inf)
    dist[rays] = np.linalg.norm(hits - pts[rays], axis=1)
    return float(np.mean(dist < tau))


def test_pumpkin_wide_steps_keep_the_rule_where_the_60_degree_ones_do_not():
    solid = pumpkin()
    d, _ = resolve_directions(None, "octa6", None)
    tau = default_tau(solid.bounding_box().diagonal)
    part = cone_partition(d, reference_sphere(ShapeProbe.from_any(solid)).center)
    sixty = thin_steps.bare_plan(solid, part, tau)
    assert sixty.bare_fails and not sixty.stepped_ok  # the 60 deg steps leave a part over the rule
    wide = wider_plan(solid, part, tau)
    assert wide is not None and wide.angle > thin_steps.MAX_ANGLE
    assert wide.stepped_excess <= MAX_EXCESS
    assert unchained(part, wide.steps, 0.05 * tau) == wide.steps  # no two touching steps block
    # independently: the input mesh cut by the stepped regions, measured with trimesh
    _, (verts, tris, _) = input_thinness(solid, tau)  # the rule's tessellation of the input (welded)
    body = manifold_of(verts, tris)
    assert body.volume() == pytest.approx(solid.volume, rel=1e-2)  # a closed mesh of the solid (chords)
    whole = trimesh.Trimesh(verts, tris)
    lo, hi = np.array(body.bounding_box()[:3]) - 10.0, np.array(body.bounding_box()[3:]) + 10.0
    pairs = [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs]
    bare = InterfaceModel(part.directions, ReferenceSphere(part.center, 1.0), pairs, list(wide.steps))
    cones = regions(bare, part, lo, hi)
    pieces = [body ^ c for c in cones]
    assert sum(p.volume() for p in pieces) == pytest.approx(body.volume(), rel=1e-6)  # they tile the input
    base = _thin_share(whole, tau)
    for p in pieces:
        m = p.to_mesh64()
        share = _thin_share(trimesh.Trimesh(np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts)), tau)
        assert share - base <= MAX_EXCESS + 0.01  # + the 3000-sample noise (s.e. 0.3 points at 2 %)
