"""The sampled signed-distance grid of the kinematic search may only skip the exact probe where it proves
the answer: its per-point error bound must hold, and every decision taken from it must equal the exact
probe's (real build123d geometry, non-convex shapes where the grid is coarse against the features).
"""

from __future__ import annotations

import numpy as np
import pytest

from core.kinematic_design.presets import preset_directions
from core.kinematic_design.search import _sample
from core.kinematic_design.teeth import DesignContext
from core.model.cones import cone_partition
from core.model.shape_probe import ShapeProbe
from core.model.sphere import reference_sphere
from core.shapes import builtin_shape


@pytest.fixture(scope="module", params=["torus", "bowl"])
def ctx(request) -> DesignContext:
    probe = ShapeProbe.from_solid(builtin_shape(request.param))
    ref = reference_sphere(probe)
    return DesignContext(probe, cone_partition(preset_directions(6), ref.center), ref, 0.02 * probe.diagonal)


def _points(ctx: DesignContext, n: int = 20000) -> np.ndarray:
    lo, hi = ctx.probe.bbox
    pad = 0.05 * ctx.probe.diagonal
    return lo - pad + np.random.default_rng(3).random((n, 3)) * (hi - lo + 2 * pad)


def test_grid_error_bound_holds(ctx):
    pts = _points(ctx)
    grid = ctx.sd_grid()
    fast, err = grid.fast_bounded(pts)
    exact = np.clip(ctx.probe.signed_distance(pts), -grid.cap, grid.cap)
    assert np.all(np.abs(fast - exact) <= err)
    # the bound is per point and tight at the nodes: no wider than half a cell diagonal, except in
    # the few cells whose samples are not 1-Lipschitz (left to the exact probe: infinite bound)
    finite = np.isfinite(err)
    assert finite.mean() > 0.99
    assert err[finite].max() <= 0.5 * np.sqrt(3.0) * grid.h * (1 + 1e-12)
    assert err[finite].mean() < 0.8 * grid.h


def test_cells_with_a_wrong_sample_are_left_to_the_exact_probe(ctx):
    """A sign error of the probe at one grid node (seen on some meshes) must not become a proof."""
    grid = ctx.sd_grid()
    node = tuple(np.argwhere(grid.values <= -0.5 * grid.cap)[0])  # a node well inside the shape
    saved_sd, saved_ok = grid.values.copy(), grid.cell_ok
    try:
        grid.values[node] = grid.cap  # flipped: "outside"
        grid.cell_ok = grid.lipschitz_cells()
        around = [tuple(np.subtract(node, d)) for d in np.ndindex(2, 2, 2)]
        assert not any(grid.cell_ok[c] for c in around)
        p = grid.lo + grid.h * (np.asarray(node) - 0.5)  # centre of one of those cells
        assert np.isinf(grid.fast_bounded(p[None])[1][0])
        assert grid.inside_with_margin(p[None], 0.01 * ctx.probe.diagonal)[0] == (
            ctx.probe.signed_distance(p[None], cap=0.02 * ctx.probe.diagonal)[0] <= -0.01 * ctx.probe.diagonal
        )
    finally:
        grid.values, grid.cell_ok = saved_sd, saved_ok


def test_grid_decisions_equal_the_exact_probe(ctx):
    pts = _points(ctx)
    grid = ctx.sd_grid()
    for frac in (0.005, 0.01, 0.02):
        margin = frac * ctx.probe.diagonal
        truth = ctx.probe.signed_distance(pts, cap=2 * margin) <= -margin
        assert np.array_equal(grid.inside_with_margin(pts, margin), truth)
        proven, unsure = grid.decision(pts, np.full(len(pts), margin))
        assert not np.any(proven & ~truth)  # never proves a point that is not inside
        assert not np.any(~proven & ~unsure & truth)  # nor one outside that is inside
        assert proven.any()  # and does decide some alone
    # a margin the clipped grid cannot judge is never proven
    proven, unsure = grid.decision(pts, np.full(len(pts), 2 * grid.cap))
    assert not proven.any() and unsure.all()


def test_check_shape_equals_exact_check(ctx):
    rng = np.random.default_rng(0)
    b = _sample(ctx, rng, np.repeat(np.arange(ctx.n_pairs), 40))
    b = b.take(np.nonzero(b.ok)[0])
    got = ctx.check_shape(b.take(np.arange(len(b))))
    tau = ctx.pair_tau[b.pair]
    sd_v = ctx.probe.signed_distance(ctx.vertices(b).reshape(-1, 3), cap=2 * tau.max()).reshape(len(b), 8)
    sd_p = ctx.probe.signed_distance(ctx.wall_proxies(b)[0].reshape(-1, 3), cap=2 * tau.max()).reshape(len(b), 16)
    ok = np.all(sd_v <= -tau[:, None], axis=1) & np.all(sd_p <= -0.5 * tau[:, None], axis=1)
    assert 0 < ok.sum() < len(b)  # both outcomes occur among the samples
    assert np.array_equal(got.ok, ok)
    viol_v = np.maximum(sd_v + tau[:, None], 0.0).max(axis=1)
    assert np.allclose(got.violation[viol_v > 0], b.violation[viol_v > 0] + viol_v[viol_v > 0])


def _winding_inside(probe: ShapeProbe, pts: np.ndarray) -> np.ndarray:
    """Inside by the generalized winding number over all triangles (brute force, the reference)."""
    tri = probe._tri
    out = np.zeros(len(pts), dtype=bool)
    for n, p in enumerate(pts):
        a, b, c = tri[:, 0] - p, tri[:, 1] - p, tri[:, 2] - p
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ij,ij->i", a, b) * lc
            + np.einsum("ij,ij->i", b, c) * la
            + np.einsum("ij,ij->i", c, a) * lb
        )
        out[n] = np.arctan2(num, den).sum() / (2 * np.pi) > 0.5
    return out


def test_probe_sign_matches_the_winding_number_on_sliver_triangles():
    """The pumpkin's fused spheres tessellate into long slivers: a single triangle normal gave the wrong
    sign for ~0.7 % of the points of its bounding box (10 mm deep inside called outside); the feature
    pseudo-normals must not."""
    probe = ShapeProbe.from_solid(builtin_shape("pumpkin"))
    lo, hi = probe.bbox
    pts = lo + np.random.default_rng(5).random((1500, 3)) * (hi - lo)
    sd = probe.signed_distance(pts)
    clear = np.abs(sd) > 0.002 * probe.diagonal  # the sign is approximate within the tessellation tolerance
    inside = _winding_inside(probe, pts[clear])
    assert inside.any() and not inside.all()
    assert np.array_equal(sd[clear] < 0, inside)
    capped = probe.signed_distance(pts[clear], cap=0.04 * probe.diagonal)
    assert np.array_equal(capped < 0, inside)
