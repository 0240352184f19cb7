"""Kinematic design stage: presets, shape probe, sphere rule, the teeth search in both modes.

Real geometry: build123d solids tessellated into a ShapeProbe once per module.  Every design
is checked here independently of the search: Algorithm 1 on contacts rebuilt from the JSON form,
every tooth vertex in its half slab, every wall-proxy corner inside the shape.
"""

from __future__ import annotations

import json

import build123d as bd
import numpy as np
import pytest

from core.kinematic_design.kinematic import KinematicResult, design_kinematic, verify_result_model
from core.kinematic_design.presets import min_facet_angle, preset_directions
from core.kinematic_design.protect import parse_regions
from core.errors import InputError
from core.model.cones import cone_partition
from core.model.rigidity import translation_dof
from core.model.shape_probe import ShapeProbe
from core.model.sphere import reference_sphere
from core.shapes import builtin_shape


@pytest.fixture(scope="module")
def sphere_probe() -> ShapeProbe:
    return ShapeProbe.from_solid(builtin_shape("sphere"))


@pytest.fixture(scope="module")
def bowl_probe() -> ShapeProbe:
    return ShapeProbe.from_solid(builtin_shape("bowl"))


@pytest.fixture(scope="module")
def box_probe() -> ShapeProbe:
    return ShapeProbe.from_solid(builtin_shape("box"))


def _check_design(probe: ShapeProbe, result: KinematicResult) -> None:
    """Independent checks of a valid result: verdict, half slabs, proxies inside, rebuilt verification."""
    assert result.valid, result.reason
    rep = result.report
    assert rep["unique_coordinate_motion"] is True, rep["reason"]
    assert rep["matches_directions"] is True
    assert rep["contacts"]["blocking"] == 0
    assert rep["contacts"]["sliding"] > 0 and rep["contacts"]["separating"] > 0
    model = result.model
    part = cone_partition(model.directions, model.sphere.center)
    assert sorted((p.i, p.j) for p in model.pairs) == sorted(part.pairs)
    n_teeth = 0
    for p in model.pairs:
        for t in p.teeth:
            n_teeth += 1
            non_owner = p.j if t.owner == p.i else p.i
            verts = p.tooth_vertices(t)
            assert np.all(part.in_half_slab(non_owner, t.owner, verts, tol=1e-9 * probe.diagonal))
            # strictly away from every other cone plane of the non-owner (junction rays stay plain)
            dist = part.plane_distances(non_owner, verts)
            for k, dk in dist.items():
                if k != t.owner:
                    assert np.all(dk - dist[t.owner] > 0)
            # junction margin: the pair's tau (teeth may reach beyond the shape as ridges, never into a third cone)
            tau = result.objective["pair_margins"][f"{p.i + 1}-{p.j + 1}"]
            for k, dk in dist.items():
                if k != t.owner:
                    assert np.all(dk - dist[t.owner] >= 0.99 * tau - 1e-9 * probe.diagonal)
            assert t.depth > 0 and t.half_u > 0 and t.half_v > 0
    assert n_teeth > 0
    # every sliding proxy the verdict rests on is a point of the realized contact: >= tau / 2 inside the shape
    from core.kinematic_design.teeth import DesignContext, batch_from_model

    ctx = DesignContext(probe, part, model.sphere, result.margin, n_arc_samples=3)
    for f in ctx.frames:
        ctx.pair_tau[f.index] = result.objective["pair_margins"][f"{f.i + 1}-{f.j + 1}"]
    b = batch_from_model(ctx, model)
    pts, _, ok = ctx.wall_proxies_in_shape(b)
    assert ok.any(axis=1).all(), "a tooth without any sliding proxy inside the shape"
    tau_s = ctx.pair_tau[b.pair][:, None]
    sd = probe.signed_distance(pts.reshape(-1, 3)).reshape(ok.shape)
    assert np.all(sd[ok] <= -0.5 * np.broadcast_to(tau_s, ok.shape)[ok] + 1e-9 * probe.diagonal)
    # the JSON form alone reproduces the verdict (contacts rebuilt from the stored teeth)
    again = KinematicResult.from_dict(json.loads(json.dumps(result.to_dict())))
    rep2 = verify_result_model(probe, again.model)
    assert rep2["unique_coordinate_motion"] is True, rep2["reason"]
    assert rep2["contacts"]["blocking"] == 0


# --------------------------------------------------------------------------- presets
def test_presets_shapes_and_determinism():
    for name, k in (("planar3", 3), ("tetra4", 4), ("octa6", 6), ("sphere9", 9), (12, 12), ("15", 15)):
        d = preset_directions(name)
        assert d.shape == (k, 3)
        assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
        assert np.array_equal(d, preset_directions(name))
    assert np.allclose(preset_directions("planar3")[:, 2], 0.0)
    for n in (5, 8, 9, 12, 15):
        # no near-coplanar hull facets: the contact graph is triangulated and rigid
        assert min_facet_angle(preset_directions(n)) > np.radians(7.9)
        cones = cone_partition(preset_directions(n), np.zeros(3))
        assert translation_dof(cones.directions, cones.pairs) == 1
    with pytest.raises(InputError):
        preset_directions("hexagon")
    with pytest.raises(InputError):
        preset_directions(1)


# --------------------------------------------------------------------------- probe and sphere rule
def test_shape_probe_matches_analytic(sphere_probe, box_probe):
    rng = np.random.default_rng(0)
    pts = rng.uniform(-60, 60, (3000, 3))
    exact = np.linalg.norm(pts, axis=1) - 50.0
    sd = sphere_probe.signed_distance(pts)
    assert np.abs(sd - exact).max() < 0.6  # tessellation sag of the sphere
    inside = sphere_probe.contains(pts, margin=2.0)
    assert np.array_equal(inside[np.abs(exact + 2.0) > 0.6], (exact <= -2.0)[np.abs(exact + 2.0) > 0.6])
    capped = sphere_probe.signed_distance(pts, cap=3.0)
    assert np.abs(capped - np.clip(exact, -3.0, 3.0)).max() < 0.6
    assert abs(sphere_probe.volume - 4 / 3 * np.pi * 50**3) / (4 / 3 * np.pi * 50**3) < 0.01
    assert np.linalg.norm(sphere_probe.centroid) < 0.1
    q = np.abs(pts) - np.array([40.0, 30.0, 25.0])
    box_exact = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    assert np.abs(box_probe.signed_distance(pts) - box_exact).max() < 1e-6
    assert abs(box_probe.volume - 80 * 60 * 50) < 1e-6
    assert box_probe.diagonal == pytest.approx(np.linalg.norm([80, 60, 50]))


def test_shape_probe_refuses_bad_meshes():
    with pytest.raises(InputError):
        ShapeProbe(np.zeros((2, 3)), np.zeros((1, 3), dtype=int))
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    with pytest.raises(InputError):
        ShapeProbe(v, np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 9]]))


def test_sphere_rule_and_override(sphere_probe, box_probe):
    ref = reference_sphere(sphere_probe)
    assert np.linalg.norm(ref.center) < 1.0
    assert ref.radius == pytest.approx(25.0, rel=0.03)
    ref_box = reference_sphere(box_probe)
    assert np.linalg.norm(ref_box.center) < 1.0 and ref_box.radius == pytest.approx(12.5, rel=0.03)
    own = reference_sphere(sphere_probe, [10, 0, 0], 20)
    assert own.radius == 20 and np.allclose(own.center, [10, 0, 0])
    with pytest.raises(InputError, match="does not fit"):
        reference_sphere(sphere_probe, [30, 0, 0], 25)
    with pytest.raises(InputError, match="outside"):
        reference_sphere(sphere_probe, [80, 0, 0])
    torus = ShapeProbe.from_solid(builtin_shape("torus"))
    ref_t = reference_sphere(torus)  # the centroid is in the hole: the rule goes into the tube
    assert np.hypot(*ref_t.center[:2]) == pytest.approx(50.0, abs=1.5)
    assert ref_t.radius == pytest.approx(11.0, rel=0.05)


# --------------------------------------------------------------------------- the search
@pytest.mark.parametrize("directions", [[[0, 0, 1], [0, 0, -1]], "planar3", "tetra4", "octa6", "sphere8"])
def test_fast_mode_unique_motion(sphere_probe, directions):
    result = design_kinematic(sphere_probe, directions, seed=0)
    _check_design(sphere_probe, result)
    assert result.mode == "fast" and result.seeds[0] == 0
    assert set(result.timings) >= {"init", "kinematic"}
    assert len(result.candidates) >= 1 and result.candidates[0] is result.model
    assert len(result.candidate_reports) == len(result.candidates)
    assert all(r["unique_coordinate_motion"] for r in result.candidate_reports)


@pytest.mark.parametrize("k,seed", [(5, 1), (7, 2)])
def test_random_directions_with_magnitudes(sphere_probe, k, seed):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(k, 3))
    d *= (rng.uniform(0.8, 1.25, k) / np.linalg.norm(d, axis=1))[:, None]  # magnitudes allowed
    result = design_kinematic(sphere_probe, d, seed=seed)
    _check_design(sphere_probe, result)
    assert np.allclose(result.model.directions, d)


def test_mesh_input_and_box(box_probe):
    # a closed mesh given as (vertices, faces)
    result = design_kinematic((box_probe.vertices, box_probe.faces), "octa6", seed=4)
    _check_design(box_probe, result)


def test_de_mode_finds_valid(sphere_probe):
    result = design_kinematic(sphere_probe, "tetra4", seed=0, mode="de", teeth_per_pair=1)
    _check_design(sphere_probe, result)
    assert result.mode == "de"
    best = result.objective
    assert best["E"] < 1e-6 and best["rank_deficiency"] == 0  # the paper's E = 0 with full rank
    assert best["evaluations"] >= 1


def test_same_seed_same_result(sphere_probe):
    a = design_kinematic(sphere_probe, "octa6", seed=7).to_dict()
    b = design_kinematic(sphere_probe, "octa6", seed=7).to_dict()
    c = design_kinematic(sphere_probe, "octa6", seed=8).to_dict()
    assert a["model"] == b["model"] and a["report"] == b["report"]
    assert a["model"] != c["model"]


def test_json_round_trip(sphere_probe):
    result = design_kinematic(sphere_probe, "tetra4", seed=3)
    text = json.dumps(result.to_dict())
    back = KinematicResult.from_dict(json.loads(text))
    d1, d2 = result.to_dict(), back.to_dict()
    assert d2["valid"] == d1["valid"] and d2["report"] == d1["report"] and d2["seeds"] == d1["seeds"]
    for p1, p2 in zip(d1["model"]["pairs"], d2["model"]["pairs"]):
        assert (p1["i"], p1["j"]) == (p2["i"], p2["j"]) and len(p1["teeth"]) == len(p2["teeth"])
        for t1, t2 in zip(p1["teeth"], p2["teeth"]):
            for key in ("center", "axis_u", "half_u", "half_v", "depth"):
                assert np.allclose(t1[key], t2[key], rtol=1e-14, atol=1e-12)
            assert t1["owner"] == t2["owner"]
    # a second round trip is exact
    assert KinematicResult.from_dict(json.loads(json.dumps(d2))).to_dict()["model"] == d2["model"]


# --------------------------------------------------------------------------- failures and bad input
def test_impossible_requests_fail_with_reason(sphere_probe):
    cube = [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    r = design_kinematic(sphere_probe, cube)
    assert not r.valid and "flexible" in r.reason and r.model is None and r.report is None
    slab = ShapeProbe.from_solid(bd.Solid.make_box(100, 100, 3))
    r = design_kinematic(slab, [[0, 0, 1], [0, 0, -1], [1, 0, 0]])
    assert not r.valid and "no buildable tooth" in r.reason
    assert r.to_dict()["valid"] is False


@pytest.mark.parametrize(
    "directions,match",
    [
        ([[0, 0, 1]], "at least 2"),
        ([[0, 0, 1], [0, 0, 1]], "same"),
        ([[0, 0, 0], [0, 0, 0], [1, 0, 0]], "directions 1 and 2 are the same"),  # two held parts
        ([[1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1], [0, 0, 0]], "part 5 is held .* inside the convex hull"),
        ([[np.nan, 0, 1], [1, 0, 0]], "NaN"),
        ([[2, 0, 0], [-2, 0, 0], [0, 2, 0], [0, -2, 0], [0.1, 0.1, 0.0]], "convex hull"),
        ("pentagram", "preset"),
    ],
)
def test_bad_directions_raise(sphere_probe, directions, match):
    with pytest.raises(InputError, match=match):
        design_kinematic(sphere_probe, directions)


def test_bad_options_raise(sphere_probe):
    with pytest.raises(InputError, match="does not fit"):
        design_kinematic(sphere_probe, "tetra4", sphere={"center": [0, 0, 0], "radius": 60})
    with pytest.raises(InputError, match="mode"):
        design_kinematic(sphere_probe, "tetra4", mode="annealing")
    with pytest.raises(InputError, match="teeth-per-pair must be a whole number from 1"):
        design_kinematic(sphere_probe, "tetra4", teeth_per_pair=0)
    with pytest.raises(InputError, match="protected"):
        design_kinematic(sphere_probe, "tetra4", protect=[[1, 2]])
    with pytest.raises(InputError):
        design_kinematic("not a shape", "tetra4")


# --------------------------------------------------------------------------- protected regions
def test_protected_region_avoided_when_avoidable(sphere_probe):
    dirs = [[0, 0, 1], [0, 0, -1]]
    region = [[50.0, 0.0, 0.0, 6.0]]  # on the equator, where the bare cut z = C_z would pass
    plain = design_kinematic(sphere_probe, dirs, seed=0)
    guarded = design_kinematic(sphere_probe, dirs, seed=0, protect=region)
    _check_design(sphere_probe, guarded)
    assert guarded.protected["crossing"] is False and guarded.protected["total"] == 0.0
    # without protection the cut does cross it: measure the plain design against the same region
    from core.kinematic_design.protect import design_area
    from core.kinematic_design.teeth import DesignContext, batch_from_model

    m = plain.model
    ctx = DesignContext(sphere_probe, cone_partition(m.directions, m.sphere.center), m.sphere, 1.0, n_arc_samples=3)
    regions = parse_regions(region, sphere_probe.diagonal)
    assert design_area(ctx, regions, batch_from_model(ctx, m)).sum() > 10.0
    assert guarded.inputs["protect"][0]["radius"] == 6.0


def test_shape_probe_refuses_open_mesh(sphere_probe):
    faces = sphere_probe.faces[1:]  # one triangle missing: a hole
    with pytest.raises(InputError, match="not closed"):
        ShapeProbe(sphere_probe.vertices, faces)


@pytest.mark.parametrize("scale,offset", [(1e-3, 0.0), (1.0, 1e4)])
def test_scale_and_placement_do_not_matter(sphere_probe, scale, offset):
    moved = ShapeProbe(sphere_probe.vertices * scale + offset, sphere_probe.faces)
    result = design_kinematic(moved, "tetra4", seed=0)
    _check_design(moved, result)
    assert result.margin == pytest.approx(0.02 * moved.diagonal, rel=1e-9)


# --------------------------------------------------------------------------- grown teeth (long sliding walls)
def _wall_area_exact(probe: ShapeProbe, model, n: int = 24) -> float:
    """Sliding wall area inside the shape (mm^2), by n x n midpoint sampling with the exact probe."""
    from core.kinematic_design.teeth import DesignContext, _model_batch

    b, _ = _model_batch(model)
    pts, _, _ = DesignContext.wall_grid(b, n, inset=0.5 / n)
    inside = probe.signed_distance(pts.reshape(-1, 3), cap=0.01 * probe.diagonal).reshape(len(b), 4, n * n) < 0
    wall = np.stack([2 * b.half_v, 2 * b.half_v, 2 * b.half_u, 2 * b.half_u], axis=1) * b.depth[:, None]
    return float((inside.mean(axis=2) * wall).sum())


@pytest.mark.parametrize(
    "shape,directions,seed,factor",
    [("bowl", "planar3", 0, 3.0), ("bowl", "planar3", 1, 3.0), ("sphere", "tetra4", 0, 1.2)],
)
def test_grown_teeth_have_more_sliding_area(sphere_probe, bowl_probe, shape, directions, seed, factor):
    probe = bowl_probe if shape == "bowl" else sphere_probe
    small = design_kinematic(probe, directions, seed=seed, grow=False)
    big = design_kinematic(probe, directions, seed=seed)
    _check_design(probe, small)
    _check_design(probe, big)  # validity unchanged: Algorithm 1 on rebuilt contacts, slabs, proxies
    assert small.objective["grown"] is False and big.objective["grown"] is True
    a_small, a_big = _wall_area_exact(probe, small.model), _wall_area_exact(probe, big.model)
    assert a_big >= factor * a_small, (a_small, a_big)
    # the reported objective is the in-shape wall area (sampled estimate within 25 % of a fine count)
    assert big.objective["sliding_area"] == pytest.approx(a_big, rel=0.25)
    assert big.objective["sliding_area_search"] < big.objective["sliding_area"]
    # teeth_per_pair counts teeth; a finger design fills its interface up to fingers.PER_PAIR a pair
    from core.kinematic_design.fingers import PER_PAIR

    cap = PER_PAIR if big.objective["fingers"] else big.teeth_per_pair
    assert big.objective["score"] > 0 and big.objective["max_teeth_per_pair"] <= cap
    # teeth of one pair never come closer than the margin (base rectangles, separating axes)
    from core.kinematic_design.teeth import rects_apart
    from core.kinematic_design.teeth import _model_batch

    b, _ = _model_batch(big.model)
    for p in np.unique(b.pair):
        idx = np.nonzero(b.pair == p)[0]
        for x in idx:
            for y in idx[idx > x]:
                assert rects_apart(b, x, b, y, 0.99 * big.margin)


def test_bowl_ridges_reach_beyond_the_shape(bowl_probe):
    big = design_kinematic(bowl_probe, "planar3", seed=0)
    _check_design(bowl_probe, big)
    outside = [np.any(bowl_probe.signed_distance(p.tooth_vertices(t)) > 0) for p in big.model.pairs for t in p.teeth]
    assert any(outside), "no tooth grew into a ridge"
    assert max(len(p.teeth) for p in big.model.pairs) >= 2  # more than one tooth per pair where they fit
    one = design_kinematic(bowl_probe, "planar3", seed=0, teeth_per_pair=1)
    _check_design(bowl_probe, one)
    # one tooth a pair; where a pair's walls are skins, the finger variant fills the interface instead
    from core.kinematic_design.fingers import PER_PAIR

    counts = [len(p.teeth) for p in one.model.pairs]
    assert max(counts) == 1 or (one.objective["fingers"] and 2 <= max(counts) <= PER_PAIR), counts
