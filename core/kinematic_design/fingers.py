"""Finger teeth: ridges across the thin walls an interface cuts, held by the faces that cross the wall.

Where a cone plane Pi_ij cuts a thin wall (a bowl's shell, a board), the growth (core.kinematic_design.grow)
turns teeth into fins lying along the wall: long sliding walls parallel to the wall's surfaces, with
less than tau of material between them and the surface (skins), which the thin-material rule refuses.
A finger crosses the wall instead: its base rectangle spans the wall's whole thickness and reaches
beyond both of its surfaces (a ridge; shape ∩ G_i cuts the rest away), so its two walls across the wall
are full-thickness sliding faces meeting the surfaces square, and nothing thin is left beside it.  A
finger alone is not a prismatic joint (it could slide out across the wall); fingers at several places
along the interface lock the pair together, which the rank test and Algorithm 1 on the rebuilt contacts
decide, as for every candidate (core.kinematic_design.kinematic asks for fingers only where the grown
design is mostly skin, and ranks skinny designs last).

Construction, per pair, in the pair's half slabs (exact for convex prisms, as every tooth):

* positions: the middles of the stretches inside the shape of max(N_ANGLES, ANGLES_PER_FINGER x PER_PAIR
  + 1) rays from C in the pair plane;
* across: the signed distance's gradient there, projected into the plane (axis_u); the wall's extent
  along +-axis_u by a march of tau / 4 steps; kept only where both surfaces are within SQUARE_DEG of
  square to the finger's walls (a wall turning a corner would leave strips of tau / tan(angle));
* rectangle: from OUTER_REACH x tau beyond one surface to e beyond the other, e in INNER_REACH x tau
  (a deeper finger needs more reach where a curved wall turns away from the straight sweep), either
  way round; width 2 WIDTH x tau;
* depth: the largest (bisection) with all 8 vertices in the half slab, both end walls END_CLEAR x tau
  outside the shape and the surface within CAP_DEG of the sweep where it crosses the cap, at most
  DEPTH_MAX x the finger's reach from C; both owners are tried;
* selection: greedily by wall area inside the shape (exact probe), owners alternating, up to PER_PAIR
  per pair (the kinematic stage's choice; teeth_per_pair counts teeth, not fingers), SEPARATION x tau apart.
"""

from __future__ import annotations

import numpy as np

from core.kinematic_design.grow import _slab_ok
from core.kinematic_design.teeth import SEPARATION, DesignContext, TeethBatch, ray_intervals, rects_apart

# fingers a pair may get, whatever teeth_per_pair (which counts teeth): as many as its interface fits
# SEPARATION x tau apart, so their number grows with the interface's length (the bowl: 6 a pair fit, 5.0x the
# mortise-and-tenon cut's sliding area, against 3.5x with teeth_per_pair's 3; docs/design.md section 15)
PER_PAIR = 12
N_ANGLES = 17  # ray angles per pair (at least)
# and at least this many per finger a pair may get: owners alternate and neighbours must keep apart, so a
# pair gets about one finger per four positions (bowl, centre on its axis: 17 angles give 4 fingers a pair)
ANGLES_PER_FINGER = 4
INNER_REACH = (1.5, 4.0, 8.0)  # reach before the wall's inner surface, x tau
WIDTH = 0.7  # finger half width across the ray, x tau (width 1.4 tau: its strips scale with it, its walls do not)
DEPTH_MAX = 0.6  # largest depth, x the finger's reach from C (as search.DEPTH_MAX)
CAP_DEG = 20.0  # largest tilt of the surface from the sweep where it crosses the cap
SQUARE_DEG = 20.0  # largest tilt of a surface from square to the finger's walls
OUTER_REACH = 1.5  # reach beyond the other surface, x tau
END_CLEAR = 1.0  # end walls this x tau outside the shape
WALL_GRID = 6  # wall samples per side for the exact area


def _batch(ctx: DesignContext, pair, side, center, axis_u, lo, hi, half_v) -> TeethBatch:
    """Fingers along axis_u (in the pair plane) over [lo, hi] from `center` (mm), half width half_v
    across, depth 0 (set later)."""
    pair, side = np.asarray(pair, int), np.asarray(side, int)
    n = ctx.normals[pair]
    au = np.asarray(axis_u, float)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = np.asarray(center, float) + (0.5 * (lo + hi))[:, None] * au
    sweep = np.where(side[:, None] == 0, -n, n)
    S = len(pair)
    return TeethBatch(
        pair,
        side,
        c,
        au,
        np.cross(n, au),
        sweep,
        0.5 * (hi - lo),
        np.asarray(half_v, float),
        np.zeros(S),
        np.ones(S, bool),
        np.zeros(S),
    )


def _gradient(ctx: DesignContext, pts: np.ndarray) -> np.ndarray:
    """(N, 3) unit gradients of the signed distance (central differences, exact probe, step tau / 4);
    0 where it vanishes."""
    h = 0.25 * ctx.tau_nominal
    offs = np.vstack([np.eye(3), -np.eye(3)]) * h
    sd = ctx.probe.signed_distance((pts[:, None, :] + offs[None]).reshape(-1, 3), cap=4 * ctx.tau_nominal).reshape(
        len(pts), 6
    )
    g = sd[:, :3] - sd[:, 3:]
    norm = np.linalg.norm(g, axis=1, keepdims=True)
    return np.where(norm > 1e-12, g / np.maximum(norm, 1e-300), 0.0)


def _across(ctx: DesignContext, pts: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(N, 3) unit directions in each point's pair plane across the wall there: the signed distance's
    gradient projected into the plane."""
    g = _gradient(ctx, pts)
    g -= (g * normals).sum(axis=1, keepdims=True) * normals
    norm = np.linalg.norm(g, axis=1, keepdims=True)
    return np.where(norm > 1e-12, g / np.maximum(norm, 1e-300), 0.0)


def _ends_clear(ctx: DesignContext, b: TeethBatch) -> np.ndarray:
    """(S,) the finger's two end walls (at +-half_u, across the ray) stay outside the shape (by END_CLEAR
    x tau): a straight finger in a curved wall must not let the wall graze its ends from inside, which
    would leave wedges thinner than tau between an end and the surface (exact probe on a wall grid)."""
    g = WALL_GRID
    pts, _, _ = ctx.wall_grid(b, g, inset=0.0)
    ends = pts[:, :2].reshape(-1, 3)
    clear = END_CLEAR * np.repeat(ctx.pair_tau[b.pair], 2 * g * g)
    return ~_within(ctx, ends, clear).reshape(len(b), -1).any(axis=1)


def _cap_square(ctx: DesignContext, b: TeethBatch) -> np.ndarray:
    """(S,) where the shape's surface crosses the finger's cap (samples within tau / 2 of it), it is
    within CAP_DEG of parallel to the sweep: the cap meets it nearly square, leaving no long strip
    thinner than tau (a straight finger deep in a curved wall meets it ever more obliquely)."""
    g = WALL_GRID
    a = np.linspace(-1.0, 1.0, g)
    A, B = (x.reshape(-1) for x in np.meshgrid(a, a, indexing="ij"))
    cap = (
        b.center[:, None, :]
        + (A[None, :, None] * b.half_u[:, None, None]) * b.axis_u[:, None, :]
        + (B[None, :, None] * b.half_v[:, None, None]) * b.axis_v[:, None, :]
        + (b.depth[:, None, None] * b.sweep[:, None, :])
    ).reshape(-1, 3)
    half = 0.5 * np.repeat(ctx.pair_tau[b.pair], g * g)
    near = _within(ctx, cap, half) & ~_within(ctx, cap, -half)
    ok = np.ones(len(cap), dtype=bool)
    idx = np.nonzero(near)[0]
    if len(idx):
        grad = _gradient(ctx, cap[idx])
        ok[idx] = np.abs((grad * np.repeat(b.sweep, g * g, axis=0)[idx]).sum(axis=1)) <= np.sin(np.radians(CAP_DEG))
    return ok.reshape(len(b), -1).all(axis=1)


def _within(ctx: DesignContext, pts: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Exactly probe.signed_distance(p) <= dist (mm, per point; > 0: outside by at most dist, < 0:
    inside by at least -dist), asking the exact probe only where the sampled grid cannot decide (SignedDistanceGrid.decision)."""
    out, unsure = ctx.sd_grid().decision(pts, -dist)
    idx = np.nonzero(unsure)[0]
    if len(idx):
        cap = 2.0 * float(np.abs(dist[idx]).max()) + 1e-9 * ctx.probe.diagonal
        out[idx] = ctx.probe.signed_distance(pts[idx], cap=cap) <= dist[idx]
    return out


def _deepest(ctx: DesignContext, b: TeethBatch, dmax: np.ndarray, steps: int = 12) -> np.ndarray:
    """Per finger the largest depth in [0, dmax] keeping all 8 vertices in the half slab and its ends
    clear of the shape (bisection: both tests only fail more as the depth grows).  0 where even a
    flat finger does not fit."""
    lo, hi = np.zeros(len(b)), dmax.copy()
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        b.depth = mid
        ok = _fits(ctx, b)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    b.depth = lo
    return lo


def _fits(ctx: DesignContext, b: TeethBatch) -> np.ndarray:
    """(S,) _slab_ok & _ends_clear & _cap_square, each probing only the fingers the ones before passed
    (the probe tests are per point: the same answers, 12 times per bisection on ~1700 rows of a bowl)."""
    ok = _slab_ok(ctx, b)
    for test in (_ends_clear, _cap_square):
        idx = np.nonzero(ok)[0]
        if len(idx):
            ok[idx] = test(ctx, b.take(idx))
    return ok


def _exact_wall_area(ctx: DesignContext, b: TeethBatch) -> np.ndarray:
    """(S,) sliding wall area inside the shape (mm^2), judged by the exact probe on a wall grid."""
    if len(b) == 0:
        return np.zeros(0)
    g = WALL_GRID
    pts, _, _ = ctx.wall_grid(b, g, inset=0.5 / g)
    inside = ctx.sd_grid().inside_with_margin(pts.reshape(-1, 3), 0.0).reshape(len(b), 4, g * g)
    wall = np.stack([2 * b.half_v, 2 * b.half_v, 2 * b.half_u, 2 * b.half_u], axis=1) * b.depth[:, None]
    return (inside.mean(axis=2) * wall).sum(axis=1)


def finger_pool(ctx: DesignContext, per_pair: int = PER_PAIR) -> list[TeethBatch | None]:
    """Per pair, the buildable fingers (see module docstring), best wall area first, in ctx.frames order;
    per_pair: the most fingers a pair may get (sets the number of positions tried)."""
    mids, pair_of = [], []
    n_angles = max(N_ANGLES, ANGLES_PER_FINGER * int(per_pair) + 1)
    for f in ctx.frames:  # wall positions: the middles of the stretches of rays from C inside the shape
        full = f.phi1 - f.phi0 >= 2 * np.pi - 1e-9
        phis = (
            np.linspace(f.phi0, f.phi1, n_angles, endpoint=False)
            if full
            else np.linspace(f.phi0, f.phi1, n_angles + 2)[1:-1]
        )
        dirs = np.cos(phis)[:, None] * f.u + np.sin(phis)[:, None] * f.v
        for r, iv in zip(dirs, ray_intervals(ctx.probe, ctx.center, dirs)):
            for a, b in iv:
                mids.append(ctx.center + 0.5 * (a + b) * r)
                pair_of.append(f.index)
    if not mids:
        return [None] * ctx.n_pairs
    mids, pair_of = np.array(mids), np.array(pair_of)
    au = _across(ctx, mids, ctx.normals[pair_of])
    good = np.linalg.norm(au, axis=1) > 0
    mids, pair_of, au = mids[good], pair_of[good], au[good]
    # the wall's extent along +-au through each middle: where a march of tau / 4 steps first leaves it
    step = 0.25 * ctx.tau_nominal
    ts = np.arange(1, int(np.ceil(0.5 * ctx.probe.diagonal / step)) + 1) * step
    ext = np.zeros((len(mids), 2))
    for c, sgn in enumerate((1.0, -1.0)):
        pts = mids[:, None, :] + sgn * ts[None, :, None] * au[:, None, :]
        inside = _within(ctx, pts.reshape(-1, 3), np.zeros(pts.shape[0] * pts.shape[1])).reshape(len(mids), -1)
        first_out = np.where(inside.all(axis=1), len(ts) - 1, np.argmin(inside, axis=1))
        ext[:, c] = ts[first_out]
    # only where both surfaces are square to the finger's walls (within SQUARE_DEG): a finger's wall
    # meeting a surface at an angle a leaves a strip of tau / tan(a) thinner than tau along it (a
    # corner where the wall turns, the base of a bowl meeting its side)
    av = np.cross(ctx.normals[pair_of], au)
    square = np.ones(len(mids), dtype=bool)
    for c, sgn in enumerate((1.0, -1.0)):
        near = mids + sgn * np.maximum(ext[:, c] - 0.5 * step, 0.0)[:, None] * au
        g = _gradient(ctx, near)
        square &= np.abs((g * av).sum(axis=1)) <= np.sin(np.radians(SQUARE_DEG))
    rows = []
    for k in np.nonzero(square)[0]:
        tau = float(ctx.pair_tau[pair_of[k]])
        for e in INNER_REACH:  # the reach beyond one surface or the other (the wall may curve either way)
            for lo, hi in (
                (-ext[k, 1] - e * tau, ext[k, 0] + OUTER_REACH * tau),
                (-ext[k, 1] - OUTER_REACH * tau, ext[k, 0] + e * tau),
            ):
                for s in (0, 1):
                    rows.append((pair_of[k], s, k, lo, hi))
    pair = np.array([r[0] for r in rows])
    idx = np.array([r[2] for r in rows])
    lo, hi = np.array([r[3] for r in rows]), np.array([r[4] for r in rows])
    tau = ctx.pair_tau[pair]
    b = _batch(ctx, pair, [r[1] for r in rows], mids[idx], au[idx], lo, hi, WIDTH * tau)
    reach = np.linalg.norm(mids[idx] - ctx.center, axis=1) + np.maximum(-lo, hi)
    _deepest(ctx, b, DEPTH_MAX * reach)
    b = b.take(np.nonzero(b.depth >= tau)[0])
    area = _exact_wall_area(ctx, b)
    b.violation = -area  # pool order (lower first), as in search.build_pools
    pools: list[TeethBatch | None] = []
    for p in range(ctx.n_pairs):
        sel = np.nonzero((b.pair == p) & (area > 0))[0]
        pools.append(b.take(sel[np.argsort(-area[sel], kind="stable")]) if len(sel) else None)
    return pools


def finger_design(
    ctx: DesignContext, design: TeethBatch, pools: list[TeethBatch | None], per_pair: int = PER_PAIR
) -> TeethBatch | None:
    """The design with each pair's teeth replaced by up to per_pair non-overlapping fingers from the
    pool, where the pair has at least two (one cannot lock its pair); other pairs keep their teeth.
    None when no pair gets fingers."""
    out, changed = [], False
    for p in range(ctx.n_pairs):
        own = design.take(np.nonzero(design.pair == p)[0])
        pool = pools[p] if p < len(pools) else None
        picked: list[int] = []
        if pool is not None:
            gap = SEPARATION * ctx.pair_tau[p]
            for s in range(len(pool)):
                if len(picked) >= per_pair:
                    break
                # owners alternate: each part gets fingers and pockets, not one part all the pockets
                if picked and pool.side[s] == pool.side[picked[-1]]:
                    continue
                if not picked or rects_apart(pool, s, pool, np.array(picked), gap).all():
                    picked.append(s)
        if len(picked) >= 2:
            out.append(pool.take(np.array(picked)))
            changed = True
        elif len(own):
            out.append(own)
    if not changed:
        return None
    fields = TeethBatch.__dataclass_fields__
    return TeethBatch(*(np.concatenate([getattr(b, f) for b in out]) for f in fields))


def skin_area(ctx: DesignContext, b: TeethBatch, grid: int = WALL_GRID) -> np.ndarray:
    """(S,) sliding wall area (mm^2) with less than tau of material behind it: wall samples inside the
    shape whose point tau further out (along the wall's outward normal, into the non-owner) is not.
    A fin lying along a thin wall is mostly skin (the thin-material rule refuses it); a finger across
    the wall has none.  Exact where the sampled grid cannot decide."""
    if len(b) == 0:
        return np.zeros(0)
    G = grid * grid
    tau = ctx.pair_tau[b.pair]
    pts, nrm, _ = ctx.wall_grid(b, grid, inset=0.5 / grid)  # nrm: into the tooth
    behind = pts - tau[:, None, None, None] * nrm[:, :, None, :]
    zero = np.zeros(2 * len(b) * 4 * G)
    ins = _within(ctx, np.concatenate([pts.reshape(-1, 3), behind.reshape(-1, 3)]), zero).reshape(2, len(b), 4, G)
    wall = np.stack([2 * b.half_v, 2 * b.half_v, 2 * b.half_u, 2 * b.half_u], axis=1) * b.depth[:, None]
    return ((ins[0] & ~ins[1]).mean(axis=2) * wall).sum(axis=1)
