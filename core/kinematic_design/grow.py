"""Growing the teeth of a valid design into long sliding walls ("ridges"), and the robustness score.

The search (core.kinematic_design.search) finds small teeth that lie wholly inside the shape.  Their
sliding walls are small, so the joints are weak.  `grow_designs` then enlarges every tooth of the
given designs, and adds more teeth (up to teeth_per_pair per pair) from the search's pools where they fit
without overlap.  Rules (docs/design.md section 4.2 "Interface model"; tiling and non-blocking stay exact):

* Buildable: all 8 prism vertices stay in the non-owner's half slab with the pair's junction margin
  tau (the analytic test of DesignContext.fit, exact for a convex prism); the rectangle may grow
  beyond the shape's surface (a "ridge": the part outside the shape is cut away by shape ∩ G_i);
  teeth of one pair (either owner) keep SEPARATION x tau apart (separating axes); extents <= GROW_MAX x diagonal.
* Contacts: the proxies of a grown wall are the extreme points (along +-a +-b of the wall's own
  coordinates) of a PROXY_GRID x PROXY_GRID grid on the wall, among the grid points >= tau / 2
  inside the shape (DesignContext.wall_proxies_in_shape); for a tooth wholly inside they are the
  four inset wall corners of the search.  Every proxy is thus a point of the realized contact.
* A move must keep the tooth's own lock: sigma_5 / sigma_1 of its proxy rows >= RATIO_KEEP x that
  of the tooth before growing (and >= 1e-6), so a tooth stays a prismatic joint of its pair.  The
  moves judge it on the sampled grid; after growing it is judged once more with the exact probe,
  and a tooth that lost it returns to its size before growing.
* Objective per tooth: its sliding wall area inside the shape (mm^2), estimated from the inside
  fraction of WALL_GRID x WALL_GRID points on each wall (signed distance interpolated on the
  context's sampled grid).  Coordinate ascent: per round each tooth tries moving each of its 4 edges
  outward by its step (and by STEP_SCALES times it, to jump over air, e.g. the inside of a bowl),
  and a deeper cap; the best improving move is kept and the step grows by 1.5, else the step halves
  (a tooth stops when its step is below tau / 2, or after GROW_ROUNDS rounds).
  An added tooth whose grown wall area stays below EXTRA_MIN_FRACTION of its pair's largest tooth
  is dropped again (16 more LP rows for little wall).

Robustness score of a design (used to rank candidates, higher is better):

    score = min(sigma_ratio / SIGMA_GOOD, 1) x A_slide

with sigma_ratio = sigma_{n-1} / sigma_1 of all sliding rows (the rank half of the validity test)
and A_slide the total sliding wall area inside the shape (mm^2).  Designs whose lock is well
conditioned (ratio >= SIGMA_GOOD; valid designs measured 0.02 - 0.08) compete on area alone; worse
conditioned ones are discounted in proportion.  Validity itself is never traded: every grown design
is re-checked with Algorithm 1 on rebuilt contacts, and a grown design that fails falls back to the
search's own teeth.
"""

from __future__ import annotations

import numpy as np

from core.kinematic_design.teeth import SEPARATION, DesignContext, TeethBatch, rects_apart

GROW_ROUNDS = 10
STEP_SCALES = (1.0, 4.0)  # each move is tried at step x these
WALL_GRID = 4
GROW_MAX = 0.6  # largest half extent / depth, as a fraction of the bounding-box diagonal
RATIO_KEEP = 0.5
SIGMA_GOOD = 0.02
EXTRA_MIN_FRACTION = 0.5  # an added tooth is kept if its wall area >= this x the pair's largest


def robustness_score(sigma_ratio: float, area: float) -> float:
    """min(sigma_ratio / SIGMA_GOOD, 1) x area (see module docstring)."""
    return float(min(max(sigma_ratio, 0.0) / SIGMA_GOOD, 1.0) * max(area, 0.0))


def _concat(batches: list[TeethBatch]) -> TeethBatch:
    fields = TeethBatch.__dataclass_fields__
    return TeethBatch(*(np.concatenate([getattr(b, f) for b in batches]) for f in fields))


def wall_area_inside(ctx: DesignContext, b: TeethBatch, grid: int = WALL_GRID) -> np.ndarray:
    """(S,) estimated sliding wall area inside the shape (mm^2) per tooth (sampled signed-distance grid)."""
    if len(b) == 0:
        return np.zeros(0)
    pts, _, _ = ctx.wall_grid(b, grid, inset=0.5 / grid)
    sd = ctx.sd_grid().fast(pts.reshape(-1, 3)).reshape(len(b), 4, grid * grid)
    frac = (sd < 0).mean(axis=2)
    wall = np.stack([2 * b.half_v, 2 * b.half_v, 2 * b.half_u, 2 * b.half_u], axis=1) * b.depth[:, None]
    return (frac * wall).sum(axis=1)


def _slab_ok(ctx: DesignContext, b: TeethBatch) -> np.ndarray:
    """All 8 vertices in the non-owner's half slab with margin tau (exact for a convex prism)."""
    tau = ctx.pair_tau[b.pair][:, None]
    m = ctx.slab_m[b.pair, b.side]
    mask = ctx.slab_mask[b.pair, b.side]
    gc = np.einsum("skd,sd->sk", m, b.center - ctx.center)
    wm = np.einsum("skd,sd->sk", m, b.sweep)
    slope = np.maximum(1.0 - wm, 0.0)
    cu = np.abs(np.einsum("skd,sd->sk", m, b.axis_u))
    cv = np.abs(np.einsum("skd,sd->sk", m, b.axis_v))
    worst = gc - cu * b.half_u[:, None] - cv * b.half_v[:, None] - b.depth[:, None] * slope
    return np.all(~mask | (worst >= tau * (1 + 1e-9)), axis=1)


def _ratio(ctx: DesignContext, b: TeethBatch, fast: bool = True) -> np.ndarray:
    """Per tooth sigma_5 / sigma_1 of its in-shape proxies, judged on the sampled grid (fast) or by
    the exact probe (fast=False); 0 when one of its 4 walls has no proxy inside the shape (the rows
    of the others may have rank 5, but a one-sided wall pair opens: the lock must be two-sided)."""
    pts, nrm, ok = ctx.wall_proxies_in_shape(b, fast=fast)
    rho = (pts - ctx.center) / ctx.length
    rows = np.concatenate([nrm, np.cross(rho, nrm)], axis=2) * ok[:, :, None]
    s = np.linalg.svd(rows, compute_uv=False)
    walls = ok.reshape(len(b), 4, 4).any(axis=2).all(axis=1)
    return np.where(walls, s[:, 4] / np.maximum(s[:, 0], 1e-300), 0.0)


def _overlaps(b: TeethBatch, group: np.ndarray, a: int, gap: float) -> bool:
    """Does tooth a of b come closer than gap to another tooth of its group?"""
    others = np.nonzero((group == group[a]) & (np.arange(len(b)) != a))[0]
    return len(others) > 0 and not rects_apart(b, a, b, others, gap).all()


def _add_pool_teeth(
    ctx: DesignContext, b: TeethBatch, pools: list[TeethBatch | None], teeth_per_pair: int
) -> TeethBatch:
    """b plus, per pair with teeth, pool teeth in pool order that keep tau from every tooth placed so far
    (up to teeth_per_pair per pair).  The separations are tested for the whole pool at once.  Pairs whose
    margin was relaxed below the nominal tau get none: their teeth may make thin walls, and a design
    takes as few of them as its lock needs."""
    extra = []
    relaxed = ctx.pair_tau < ctx.tau_nominal * (1 - 1e-12)
    for p in range(ctx.n_pairs):
        pool = pools[p] if p < len(pools) else None
        own = np.nonzero(b.pair == p)[0]
        have = len(own)
        if pool is None or have == 0 or have >= teeth_per_pair or relaxed[p]:
            continue
        idx = np.arange(len(pool))
        gap = SEPARATION * ctx.pair_tau[p]
        free = rects_apart(pool, idx[:, None], b, own[None, :], gap).all(axis=1)  # clear of the design's teeth
        picked: list[int] = []
        for s in idx:
            if have >= teeth_per_pair:
                break
            if free[s]:
                picked.append(int(s))
                have += 1
                free &= rects_apart(pool, idx, pool, s, gap)  # and of the new one
        if picked:
            extra.append(pool.take(np.array(picked)))
    return _concat([b] + extra) if extra else b


def grow_designs(
    ctx: DesignContext, batches: list[TeethBatch], teeth_per_pair: int, pools: list[TeethBatch | None] | None = None
) -> list[TeethBatch]:
    """Grown copies of the designs (see module docstring); the inputs are left unchanged."""
    parts, group_of, added_of = [], [], []
    P = ctx.n_pairs
    for d, b in enumerate(batches):
        b = b.take(np.arange(len(b)))
        n_own = len(b)
        if pools is not None:  # more teeth per pair from the search's pools, where they fit
            b = _add_pool_teeth(ctx, b, pools, teeth_per_pair)
        added_of.append(np.arange(len(b)) >= n_own)
        parts.append(b)
        group_of.append(d * P + b.pair)
    if not parts:
        return []
    g = _concat(parts)
    group = np.concatenate(group_of)
    added = np.concatenate(added_of)
    S = len(g)
    g.ok = np.ones(S, dtype=bool)
    g.violation = np.zeros(S)
    start_state = g.take(np.arange(S))
    lim = GROW_MAX * ctx.probe.diagonal
    ratio0 = _ratio(ctx, g)
    floor = np.maximum(RATIO_KEEP * ratio0, 1e-6)
    area = wall_area_inside(ctx, g)
    step = np.maximum(np.maximum(g.half_u, g.half_v), g.depth)
    multi = np.bincount(group)[group] > 1  # teeth that share their pair with another
    scales = np.array(STEP_SCALES)
    moves = 5 * len(scales)
    min_step = 0.5 * ctx.pair_tau[g.pair]
    for _ in range(GROW_ROUNDS):
        act = np.nonzero(step >= min_step)[0]  # teeth whose step is still worth a try
        if len(act) == 0:
            break
        rep = np.repeat(act, moves)
        mv = np.tile(np.arange(moves), len(act))
        cand = g.take(rep)
        st = step[rep] * scales[mv // 5]  # each move at every scale (jumps over air gaps)
        mv = mv % 5
        for k, (axis, sign) in enumerate(((0, 1), (0, -1), (1, 1), (1, -1))):
            sel = mv == k
            vec = cand.axis_u if axis == 0 else cand.axis_v
            cand.center[sel] += 0.5 * sign * st[sel, None] * vec[sel]
            if axis == 0:
                cand.half_u[sel] += 0.5 * st[sel]
            else:
                cand.half_v[sel] += 0.5 * st[sel]
        cand.depth[mv == 4] += st[mv == 4]
        ok = _slab_ok(ctx, cand) & (cand.half_u <= lim) & (cand.half_v <= lim) & (cand.depth <= lim)
        new_area = np.full(len(cand), -1.0)
        fits = np.nonzero(ok)[0]  # most moves leave the half slab: judge the wall area of the rest only
        new_area[fits] = wall_area_inside(ctx, cand.take(fits))
        better = ok & (new_area > area[rep] * (1 + 1e-3) + 1e-12 * ctx.length**2)
        sc = np.where(better, new_area, -1.0).reshape(len(act), moves)
        best = np.zeros(S, dtype=int)
        best[act] = sc.argmax(axis=1)
        moved = np.zeros(S, dtype=bool)
        moved[act] = sc.max(axis=1) > 0
        pos = np.full(S, -1)
        pos[act] = np.arange(len(act))
        idx = np.nonzero(moved)[0]
        if len(idx):  # the tooth's own lock, judged for the chosen move only
            r = _ratio(ctx, cand.take(pos[idx] * moves + best[idx]))
            moved[idx[r < floor[idx]]] = False
        # apply all moves, then undo those that bring two teeth of a pair closer than tau (in order,
        # against the current state, so the teeth left standing never overlap)
        old = g.take(np.arange(S))
        src = np.maximum(pos, 0) * moves + best
        mv_idx = np.nonzero(moved)[0]
        for f in ("center", "half_u", "half_v", "depth"):
            getattr(g, f)[mv_idx] = getattr(cand, f)[src[mv_idx]]
        for s in mv_idx[multi[mv_idx]]:
            if _overlaps(g, group, s, SEPARATION * ctx.pair_tau[g.pair[s]]):
                for f in ("center", "half_u", "half_v", "depth"):
                    getattr(g, f)[s] = getattr(old, f)[s]
                moved[s] = False
        area[moved] = new_area[src[moved]]
        step = np.where(moved, 1.5 * step, 0.5 * step)
    return _settle(ctx, g, start_state, area, group, added, parts)


def _settle(
    ctx: DesignContext,
    g: TeethBatch,
    start_state: TeethBatch,
    area: np.ndarray,
    group: np.ndarray,
    added: np.ndarray,
    parts: list[TeethBatch],
) -> list[TeethBatch]:
    """The grown teeth `g` (all designs concatenated) checked and split back into one batch per design:
    a tooth whose lock the exact probe no longer finds goes back to `start_state`, and an added tooth
    whose wall area (mm^2, `area`) stayed below EXTRA_MIN_FRACTION of its pair's best is left out.
    group: design * n_pairs + pair of each tooth; added: the tooth came from the pools."""
    S = len(g)
    # the moves were judged on the sampled grid, which is coarse next to a thin wall (a small tooth in
    # the base of a bowl): the tooth's own lock is judged again with the exact probe, on the proxies
    # Algorithm 1 will use, and a tooth that lost it goes back to its size before growing (which
    # lies inside its grown self, so it comes no nearer any other tooth)
    r = _ratio(ctx, _concat([start_state, g]), fast=False)
    lost = r[S:] < np.maximum(RATIO_KEEP * r[:S], 1e-6)
    if lost.any():
        for f in ("center", "half_u", "half_v", "depth"):
            getattr(g, f)[lost] = getattr(start_state, f)[lost]
        area[lost] = wall_area_inside(ctx, g.take(np.nonzero(lost)[0]))
    # an added tooth that stayed small costs 16 LP rows for little wall: keep only the strong ones
    keep = np.ones(S, dtype=bool)
    for grp in np.unique(group):
        idx = np.nonzero(group == grp)[0]
        top = area[idx].max()
        keep[idx] = ~added[idx] | (area[idx] >= EXTRA_MIN_FRACTION * top)
    out, start = [], 0
    for b in parts:
        sel = np.arange(start, start + len(b))
        out.append(g.take(sel[keep[sel]]))
        start += len(b)
    return out
