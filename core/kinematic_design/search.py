"""The kinematic search on tooth proxies: a fast default and the paper's differential evolution.

Validity (docs/design.md sections 3 "Unique motion" and 4.3, paper Prop. 3.3): the sliding rows B_s of all
wall proxies, which have the target motion Y* in their null space by construction, must have rank ncols - 1 and admit
y >= 1 with B_s^T y = 0 (`core.kinematics.lp.sliding_lock_test`).  Caps and cone planes separate.

Fast mode ("fast"): pairs decouple.  One tooth alone is a prismatic joint between its two parts
(pair rank 5), and prismatic joints on the edges of a triangulated contact graph leave only the
target motion (the edge vectors t_i - t_j of a triangle are independent).  So per pair we sample
a small batch of teeth (vectorized: slab fit, shape test, pair sigma ratio), keep a pool of the
buildable ones ranked by (protected-region penalty, -pair sigma ratio), and assemble candidate
designs from the pools; each candidate gets the rank half of the test (SVD of all proxies'
sliding rows, `rank_test`) and the candidates are ranked by (penalty, global sigma ratio).  The
final judge is Algorithm 1 on contacts rebuilt from the teeth (core.kinematic_design.kinematic), which runs
the LPs; so no candidate pays for two LPs.  If no candidate has full rank with n teeth per pair,
n is raised (adding non-overlapping teeth) up to teeth_per_pair.  Pools of pairs whose margin had to be
relaxed below tau (thin teeth) are left out of the candidates unless fast_search(thin=True) is
asked for them: the fallback when no candidate without them is valid.

Reference mode ("de"): the paper's scheme.  Variables per tooth: 8 numbers in [0, 1] mapped by
`teeth_from_unit`, the sampler's own parametrization (position on gamma, stretch of the ray, rho,
theta, half extents, depth), for n teeth per pair; objective E = optimum of the deadlock LP (paper Eq. 4,
`max_opening`) on the sliding rows projected onto Y*-perp, + (ncols - 1 - rank), + 0.1 x the
buildability violation (mm / R), + the protected-region penalty, all on the teeth that fit (the
others are left out of the design); valid iff E's LP part is 0 and the rank is full.  scipy's differential_evolution, several seeds, n raised up to
teeth_per_pair; it stops as soon as a valid design is found.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import differential_evolution

from core.kinematic_design import protect as prot
from core.kinematic_design.teeth import SEPARATION, DesignContext, TeethBatch, rects_apart
from core.kinematics.lp import (
    RANK_RTOL,
    LPFailure,
    max_opening,
    numerical_rank,
    orthogonal_complement,
    singular_values,
    sliding_lock_test,
)
from core.kinematics.matrix import contact_matrix
from core.model.rigidity import translation_dof

RHO_RANGE = (0.35, 0.95)  # tooth centre distance from C, as a fraction of the shape's extent along gamma
HALF_MAX = 0.35  # largest half extent, fraction of the pair's size
DEPTH_MAX = 0.6  # largest depth, fraction of the pair's size
HALF_MIN = 0.6  # smallest half extent of a proposed tooth, x the pair's margin tau
# tight proposals (pairs where the normal ones found nothing): the realization calls a tooth thin
# below a width of 0.98 tau (core.realize.teeth.thin_reasons); 2 x 0.51 tau leaves room for a
# B-rep diagonal a little longer than the probe's
HALF_MIN_TIGHT = 0.51
HALF_MAX_TIGHT = 1.5  # x tau
DEPTH_TIGHT = 1.5  # x tau
TIGHT_PER_ROUND = 48  # tight proposals per pair and round
VIOLATION_WEIGHT = 0.1  # DE: weight of the not-fitting amount (mm / R) against the LP objective


@dataclass
class Candidate:
    batch: TeethBatch
    valid: bool
    sigma_ratio: float
    penalty: float
    n_per_pair: int
    objective: float = 0.0
    seed: int = 0
    extra: dict = field(default_factory=dict)


def global_test(ctx: DesignContext, batch: TeethBatch) -> tuple[bool, float]:
    """sliding_lock_test on the wall proxies of all teeth (rows conditioned at C with length R)."""
    if len(batch) == 0:
        return False, 0.0
    cm = contact_matrix(ctx.sliding_contacts(batch), ctx.n_parts, reference=ctx.center, length=ctx.length)
    return sliding_lock_test(cm.rows)


def rank_test(ctx: DesignContext, batch: TeethBatch, in_shape: bool | str = False) -> tuple[bool, float]:
    """The rank half of the validity test (no LP): sigma_{n-1} / sigma_1 of the proxies' sliding rows.

    The fast mode ranks candidates with it and leaves the rest of the judgement to Algorithm 1 on
    the rebuilt contacts (which includes the LP), so no candidate costs two LPs.
    """
    if len(batch) == 0:
        return False, 0.0
    # in_shape: proxies of ridges (True: exact probe, "fast": sampled grid; see DesignContext.wall_proxies_in_shape)
    rows = contact_matrix(
        ctx.sliding_contacts(batch, in_shape=in_shape), ctx.n_parts, reference=ctx.center, length=ctx.length
    ).rows
    m, n = rows.shape
    if m < n - 1:
        return False, 0.0
    sv = singular_values(rows)
    ratio = float(sv[n - 2] / sv[0]) if n >= 2 and sv[0] > 0 else 0.0
    return ratio > RANK_RTOL, ratio


def _sample(
    ctx: DesignContext, rng: np.random.Generator, pairs: np.ndarray, tight: bool = False, floor: float | None = None
) -> TeethBatch:
    """Random teeth for the given pair indices (one per entry).

    Position: one of the pair's arc angles (jittered), then one stretch of that ray inside the
    shape, chosen with weight length x distance (far stretches of the cone face are wider),
    then rho in it.  The proposal already respects the shape roughly: the rectangle's radial
    reach stays tau-clear of the stretch's ends and, for the stretch that starts at C, the depth
    stays below what a ball of radius (exit - tau) around C allows; the exact slab fit and shape
    test follow.  floor: see teeth_from_unit.
    """
    n = len(pairs)
    z = rng.random((n, UNIT_DIM))
    side = rng.integers(0, 2, n)
    return teeth_from_unit(ctx, pairs, z, side, tight=tight, floor=floor)


UNIT_DIM = 8


def teeth_from_unit(
    ctx: DesignContext,
    pairs: np.ndarray,
    z: np.ndarray,
    side: np.ndarray,
    tight: bool = False,
    floor: float | None = None,
) -> TeethBatch:
    """Teeth from numbers in [0, 1]^8 each (the sampler's and DE's common parametrization):
    angle index, angle jitter, stretch, theta, half_u, half_v, rho, depth (see _sample).

    tight=True proposes for pairs where the normal proposal found nothing: the smallest teeth that
    are not thin, whatever the pair's margin (sizes from the nominal tau: half_v HALF_MIN_TIGHT x tau,
    half_u up to HALF_MAX_TIGHT x tau, depth tau to DEPTH_TIGHT x tau, kept so by the fit), centred no
    nearer C than such a tooth needs to clear the other cone planes, and the pair's margin (not 1.5 x
    it) kept from the stretch's ends.  floor (mm): the smallest half extent of tight and normal proposals
    alike (build_pools's fallback for the tool's bound); None: ctx.min_half for tight ones only."""
    pairs = np.asarray(pairs, dtype=int)
    z = np.clip(np.asarray(z, dtype=float).reshape(len(pairs), UNIT_DIM), 0.0, 1.0)
    tau = ctx.pair_tau[pairs]
    size = np.full(len(pairs), ctx.tau_nominal) if tight else tau  # scale of the extents
    k = np.minimum(np.searchsorted(ctx.ang_cdf, z[:, 0]), len(ctx.ang_cdf) - 1)
    phi = ctx.phis[pairs, k] + ctx.spacing[pairs] * (z[:, 1] - 0.5)
    cdf = ctx.iv_cdf[pairs, k]  # (n, m_iv)
    c = np.minimum((cdf < z[:, 2:3]).sum(axis=1), cdf.shape[1] - 1)
    a_in, a_out = ctx.iv[pairs, k, c, 0], ctx.iv[pairs, k, c, 1]
    ext = a_out - a_in
    theta = np.pi * z[:, 3]
    # tight: no narrower than the process allows either (cnc3: 4R - C, DesignContext.min_half)
    hmin = np.maximum(HALF_MIN_TIGHT * size, ctx.min_half if floor is None else floor) if tight else HALF_MIN * size
    if floor is not None and not tight:
        hmin = np.maximum(hmin, floor)
    end = (1.0 if tight else 1.5) * tau  # room kept from the stretch's ends (the vertices must be tau inside)
    hmax = np.maximum(HALF_MAX * np.maximum(ext, a_out * (a_in == 0)), hmin * 1.01)
    if tight:
        hmax = np.minimum(hmax, np.maximum(HALF_MAX_TIGHT * size, hmin * 1.01))
    hu = hmin + (hmax - hmin) * z[:, 4]
    # tight: the short side at its minimum (theta turns it across a narrow strip of the cone face)
    hv = hmin + (0.0 if tight else 1.0) * (hmax - hmin) * z[:, 5]
    cs, sn = np.abs(np.cos(theta)), np.abs(np.sin(theta))
    reach_r = hu * cs + hv * sn
    reach_t = hu * sn + hv * cs
    start = a_in == 0
    rho_lo = np.where(start, RHO_RANGE[0] * a_out + 0.5 * reach_r, a_in + end + reach_r)
    if tight:  # and no nearer C than the smallest such tooth needs to clear the other cone planes
        rho_lo = np.maximum(rho_lo, _rho_min_tight(ctx, pairs, side, phi, theta, hmin, size, tau))
    rho_hi = np.maximum(a_out - end - reach_r, rho_lo)
    rho = rho_lo + (rho_hi - rho_lo) * z[:, 6]
    far = np.hypot(rho + reach_r, reach_t)
    dmax = np.where(start, np.sqrt(np.maximum((a_out - end) ** 2 - far**2, 0.0)), 0.5 * ext)
    dmax = np.minimum(dmax, DEPTH_MAX * a_out)
    if tight:
        dmax = np.minimum(dmax, DEPTH_TIGHT * size)
    depth = size + np.maximum(dmax - size, 0.0) * z[:, 7]
    if not tight and floor is None:
        return ctx.make_teeth(pairs, side, phi, rho, theta, hu, hv, depth)
    if not tight:  # the fit keeps the floor too (its own default: 0.6 x the pair's margin)
        return ctx.make_teeth(pairs, side, phi, rho, theta, hu, hv, depth, min_half=np.maximum(0.6 * tau, floor))
    return ctx.make_teeth(pairs, side, phi, rho, theta, hu, hv, depth, min_half=hmin, min_depth=size)


def _rho_min_tight(ctx: DesignContext, pairs, side, phi, theta, hmin, depth, margin) -> np.ndarray:
    """Smallest centre distance rho (mm) at which a tooth with half extents hmin and the given depth
    at (phi, theta) keeps `margin` from every other cone plane of the non-owner (the fit's conditions
    at rho x r(phi)); 0 where no plane limits it."""
    n, r, au, av = ctx.tooth_axes(pairs, phi, theta)
    w = np.where(side[:, None] == 0, -n, n)
    m = ctx.slab_m[pairs, side]  # (S, k, 3)
    mask = ctx.slab_mask[pairs, side]
    mr = np.einsum("skd,sd->sk", m, r)
    need = (
        margin[:, None]
        + depth[:, None] * np.maximum(1.0 - np.einsum("skd,sd->sk", m, w), 0.0)
        + hmin[:, None] * (np.abs(np.einsum("skd,sd->sk", m, au)) + np.abs(np.einsum("skd,sd->sk", m, av)))
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(mask & (mr > 1e-12), need / mr, np.where(mask, np.inf, 0.0))
    lo = lo.max(axis=1) if lo.shape[1] else np.zeros(len(pairs))
    return np.where(np.isfinite(lo), lo, 0.0)  # a plane the ray never clears: the fit rejects the tooth


def _concat(batches: list[TeethBatch]) -> TeethBatch:
    fields = TeethBatch.__dataclass_fields__
    return TeethBatch(*(np.concatenate([getattr(b, f) for b in batches]) for f in fields))


def _tooth_penalty(ctx, regions, batch: TeethBatch) -> np.ndarray:
    if not regions:
        return np.zeros(len(batch))
    return (prot.teeth_area(ctx, regions, batch) / ctx.length**2).sum(axis=1)


def build_pools(
    ctx: DesignContext,
    rng: np.random.Generator,
    regions,
    target: int,
    per_round: int = 8,
    rounds_per_margin: int = 3,
    margin_steps: tuple[float, ...] = (1.0, 0.5, 0.25),
) -> list[TeethBatch | None]:
    """Per pair, a pool of buildable teeth ranked by (penalty, -pair sigma ratio).

    A pair in which nothing fits after `rounds_per_margin` rounds first gets as many rounds of
    tight proposals (teeth_from_unit(tight=True), TIGHT_PER_ROUND per pair) at the full margin;
    only if those find nothing either is its margin relaxed to the next step of margin_steps (times
    the nominal tau: its teeth may then come nearer than tau to a third part's cone plane), where
    tight proposals (width and depth still >= tau) come first and normal ones (scaled by the relaxed
    margin) only for pairs still empty.  ctx.pair_tau keeps each pair's final margin.

    Fallback (ctx.tool_half > 0, cnc3): a pair none of whose teeth is as wide as the tool's bound 2R + C
    (tight ones held at 4R - C found no room, the relaxed normal ones are narrower) is sampled again from
    the full margin with every proposal at least 2R + C wide, and takes those teeth if it finds any.  It
    draws after all the others, so pairs that need no fallback keep their teeth.
    """
    P = ctx.n_pairs
    found: list[list[TeethBatch]] = [[] for _ in range(P)]
    counts = np.zeros(P, dtype=int)
    fill = (rng, regions, target, per_round, rounds_per_margin, margin_steps)
    _fill_pools(ctx, *fill, found, counts, np.ones(P, dtype=bool), None)
    narrow = np.array([not any(_tool_wide(ctx, b).any() for b in found[p]) for p in range(P)])
    if ctx.tool_half > 0 and narrow.any():
        kept = (ctx.pair_tau.copy(), [list(f) for f in found], counts.copy())
        ctx.pair_tau[narrow] = ctx.tau_nominal
        for p in np.nonzero(narrow)[0]:
            found[p], counts[p] = [], 0
        _fill_pools(ctx, *fill, found, counts, narrow, ctx.tool_half)
        for p in np.nonzero(narrow & (counts == 0))[0]:  # nothing that wide fits: keep what it had
            ctx.pair_tau[p], found[p], counts[p] = kept[0][p], kept[1][p], kept[2][p]
    pools: list[TeethBatch | None] = []
    for p in range(P):
        if found[p]:
            pool = _concat(found[p])
            pools.append(pool.take(np.argsort(pool.violation, kind="stable")))
        else:
            pools.append(None)
    return pools


def _tool_wide(ctx: DesignContext, b: TeethBatch) -> np.ndarray:
    """Per tooth of b: is its short side at least the tool's bound 2 ctx.tool_half?"""
    return 2 * np.minimum(b.half_u, b.half_v) >= 2 * ctx.tool_half * (1 - 1e-9)


def _fill_pools(
    ctx: DesignContext,
    rng: np.random.Generator,
    regions,
    target: int,
    per_round: int,
    rounds_per_margin: int,
    margin_steps: tuple[float, ...],
    found: list[list[TeethBatch]],
    counts: np.ndarray,
    active: np.ndarray,
    floor: float | None,
) -> None:
    """build_pools's rounds for the active pairs (bool mask): found[p] and counts[p] gain their teeth;
    floor: teeth_from_unit's."""
    # full margin (normal, then tight proposals); then each relaxed margin with tight proposals first
    # (sizes still >= tau: only the walls to the third parts get thinner), then the normal ones
    levels = [(margin_steps[0], False), (margin_steps[0], True)] + [
        (m, t) for m in margin_steps[1:] for t in (True, False)
    ]
    for level, (step, tight) in enumerate(levels):
        if level > 0:
            empty = (counts == 0) & active
            if not empty.any():
                break
            ctx.pair_tau[empty] = ctx.tau_nominal * step
        for rnd in range(rounds_per_margin):
            need = np.nonzero((counts < target) & active)[0]
            if level > 0:
                # only the pairs still empty: a pair that found teeth at this margin with tight proposals
                # keeps those (not thin in width or depth) rather than adding smaller normal ones
                need = need[(ctx.pair_tau[need] == ctx.tau_nominal * step) & (counts[need] == 0)]
            if len(need) == 0:
                break
            k = TIGHT_PER_ROUND if tight else per_round * (1 if rnd < 2 else 3)  # hard pairs get bigger batches
            b = _sample(ctx, rng, np.repeat(need, k), tight=tight, floor=floor)
            idx = np.nonzero(b.ok)[0]
            if len(idx) == 0:
                continue
            b = ctx.check_shape(b.take(idx))
            idx = np.nonzero(b.ok)[0]
            if len(idx) == 0:
                continue
            b = b.take(idx)
            ratio = ctx.pair_ratio(b)
            good = ratio > 1e-6
            b = b.take(np.nonzero(good)[0])
            # sort key (lower is better), kept in the violation field of the pool
            b.violation = -ratio[good] + 1e3 * _tooth_penalty(ctx, regions, b)
            for p in np.unique(b.pair):
                sel = np.nonzero(b.pair == p)[0]
                found[p].append(b.take(sel))
                counts[p] += len(sel)


def _pick(pools, c: int, n_per_pair: int, gap: float) -> TeethBatch | None:
    """Candidate c: per pair the c-th best tooth, plus (n_per_pair - 1) more that do not overlap it."""
    chosen = []
    for pool in pools:
        if pool is None or len(pool) == 0:
            continue
        first = c % len(pool)
        picked = [first]
        for s in range(len(pool)):
            if len(picked) >= n_per_pair:
                break
            if s in picked:
                continue
            if rects_apart(pool, s, pool, np.array(picked), gap).all():
                picked.append(s)
        chosen.append(pool.take(np.array(picked)))
    if not chosen:
        return None
    return _concat(chosen)


def thin_pairs(ctx: DesignContext) -> np.ndarray:
    """Pair indices whose margin had to be relaxed below the nominal tau (their teeth may be thin)."""
    return np.nonzero(ctx.pair_tau < ctx.tau_nominal * (1 - 1e-12))[0]


def rigidity_dof(ctx: DesignContext, pairs) -> int:
    """Motions left by prismatic joints (one tooth each) on these pair indices alone, the target included.

    Such a joint keeps its two parts' rotations equal and lets them translate relative to each other
    along n_ij = t_i - t_j only: the translation DOF of the graph of these pairs (core.model.rigidity).
    1 means only the target motion: no design with teeth on these pairs only can be valid otherwise.
    """
    edges = [(ctx.frames[int(p)].i, ctx.frames[int(p)].j) for p in pairs]
    return translation_dof(ctx.partition.directions, edges)


def pairs_rigid(ctx: DesignContext, pairs) -> bool:
    """rigidity_dof(ctx, pairs) == 1: prismatic joints on these pairs leave only the target motion."""
    return rigidity_dof(ctx, pairs) == 1


def _fewest_relaxed(ctx: DesignContext, pools, relaxed: set[int]) -> set[int] | None:
    """A small set of relaxed pairs that, with the full-margin pairs, leaves only the target motion:
    relaxed pairs in the order of their best tooth, each taken if it removes a motion; None if even
    all of them do not suffice."""
    have = [p for p, pool in enumerate(pools) if pool is not None and len(pool) and p not in relaxed]
    spare = sorted(
        (p for p in relaxed if pools[p] is not None and len(pools[p])), key=lambda p: (float(pools[p].violation[0]), p)
    )
    dof = rigidity_dof(ctx, have)
    used: set[int] = set()
    for p in spare:
        if dof == 1:
            break
        d = rigidity_dof(ctx, have + sorted(used | {p}))
        if d < dof:
            used.add(p)
            dof = d
    return used if dof == 1 else None


def fast_search(
    ctx: DesignContext, seed: int, regions, teeth_per_pair: int, n_candidates: int, thin: bool = False
) -> list[Candidate]:
    """Candidates from per-pair pools (see module docstring).

    thin=False samples the pools (kept in ctx.pools) and leaves out the pairs whose margin was
    relaxed (thin_pairs): those stay plain cone faces, and the other pairs must lock the motion.
    thin=True reuses the pools of the last call for the fallback when no design without thin teeth
    exists: candidates with teeth on the fewest relaxed pairs that can lock the motion
    (_fewest_relaxed), then with teeth on all of them; extra["thin"] counts the relaxed pairs used.
    """
    if not thin:
        rng = np.random.default_rng(seed)
        ctx.pools = build_pools(ctx, rng, regions, target=max(n_candidates, 3))
    pools = ctx.pools  # the growth stage adds teeth from these (core.kinematic_design.grow)
    relaxed = set(thin_pairs(ctx).tolist())
    if not thin:
        variants = [set()]
    else:
        few = _fewest_relaxed(ctx, pools, relaxed)
        variants = [few] if few is not None else []
        if few != relaxed:
            variants.append(relaxed)
    out: list[Candidate] = []
    for use in variants:
        vp = [None if (p in relaxed and p not in use) else pool for p, pool in enumerate(pools)]
        used = sorted(p for p in use if vp[p] is not None and len(vp[p]))
        if not pairs_rigid(ctx, [p for p, pool in enumerate(vp) if pool is not None and len(pool)]):
            continue  # every candidate would fail the rank test: skip them
        found: list[Candidate] = []
        for n_per in range(1, teeth_per_pair + 1):
            for c in range(max(n_candidates, 1) * 2):
                batch = _pick(vp, c, n_per, SEPARATION * ctx.tau)
                if batch is None:
                    break
                if any(
                    len(x.batch) == len(batch) and np.array_equal(x.batch.center, batch.center) for x in out + found
                ):
                    continue  # pools shorter than c repeat their teeth: same design as an earlier candidate
                valid, ratio = rank_test(ctx, batch)
                pen = prot.penalty(prot.design_area(ctx, regions, batch), ctx.length) if regions else 0.0
                found.append(
                    Candidate(
                        batch,
                        bool(valid),
                        float(ratio),
                        pen,
                        n_per,
                        seed=seed,
                        extra={"thin": len(used), "thin_pairs": used},
                    )
                )
                if sum(x.valid for x in found) >= n_candidates:
                    break
            if any(x.valid for x in found):
                break
        out.extend(found)
    return out


# --------------------------------------------------------------------------- differential evolution
class DEProblem:
    """The paper's objective over tooth parameters in [0, 1]^D (UNIT_DIM per tooth, side fixed by index)."""

    def __init__(self, ctx: DesignContext, n_per_pair: int, regions) -> None:
        self.ctx = ctx
        self.n = n_per_pair
        self.regions = regions
        P = ctx.n_pairs
        self.pairs = np.repeat(np.arange(P), n_per_pair)
        self.sides = (self.pairs + np.tile(np.arange(n_per_pair), P)) % 2
        self.dim = UNIT_DIM * len(self.pairs)
        self.y_star = None
        self.evals = 0
        self.valid_seen: list[tuple[float, np.ndarray]] = []
        self.lp_failures = 0

    def teeth(self, x: np.ndarray) -> TeethBatch:
        b = teeth_from_unit(self.ctx, self.pairs, np.asarray(x).reshape(-1, UNIT_DIM), self.sides)
        b = self.ctx.check_shape(b)
        # teeth of one pair must not overlap: a later overlapping tooth counts as not fitting
        for p in range(self.ctx.n_pairs):
            idx = np.nonzero(self.pairs == p)[0]
            for a_pos, a in enumerate(idx):
                earlier = idx[:a_pos][b.ok[idx[:a_pos]]]
                if (
                    b.ok[a]
                    and len(earlier)
                    and not rects_apart(b, a, b, earlier, SEPARATION * self.ctx.pair_tau[p]).all()
                ):
                    b.ok[a] = False
                    b.violation[a] += self.ctx.pair_tau[p]
        return b

    def evaluate(self, x: np.ndarray) -> tuple[float, bool, TeethBatch]:
        """Objective, validity, and the teeth (only the fitting ones count as contacts)."""
        self.evals += 1
        ctx = self.ctx
        b = self.teeth(x)
        viol = float(b.violation.sum()) / ctx.length
        fit = b.take(np.nonzero(b.ok)[0])
        n = 6 * (ctx.n_parts - 1)
        if len(fit) == 0:
            return 1.0 * n + viol + 1.0, False, fit
        cm = contact_matrix(ctx.sliding_contacts(fit), ctx.n_parts, reference=ctx.center, length=ctx.length)
        if self.y_star is None:
            self.y_star = cm.conditioned_from_translations(ctx.partition.directions)
        basis = orthogonal_complement(self.y_star)
        proj = cm.rows @ basis
        rank_def = (n - 1) - numerical_rank(proj)
        try:
            e_lp = max_opening(proj).value
        except LPFailure:
            # HiGHS sometimes ends with an unknown status and no objective (docs/design.md section 8, "LPs"):
            # count it as the worst LP value, so this individual is simply not valid
            self.lp_failures += 1
            e_lp = float(len(proj))
        pen = prot.penalty(prot.design_area(ctx, self.regions, fit), ctx.length) if self.regions else 0.0
        # teeth that do not fit are left out of the design (not built, not counted as contacts); the
        # fitted ones must lock everything on their own.  The small violation term still pulls the
        # population toward fitting teeth, which is what raises the rank.
        valid = e_lp < 0.5 and rank_def == 0
        self.last_terms = {"E": float(e_lp), "rank_deficiency": int(rank_def), "violation": viol, "penalty": pen}
        val = float(e_lp + rank_def + VIOLATION_WEIGHT * viol + pen)
        if valid:
            self.valid_seen.append((val, np.array(x, dtype=float)))
        return val, bool(valid), fit


def de_search(
    ctx: DesignContext,
    seeds: list[int],
    regions,
    teeth_per_pair: int,
    n_candidates: int,
    popsize: int = 12,
    maxiter: int = 40,
    time_limit: float | None = None,
) -> tuple[list[Candidate], list[int]]:
    """Returns the candidates and the seeds actually run (it stops at the first seed that finds a valid design)."""
    out: list[Candidate] = []
    ran: list[int] = []
    t0 = time.perf_counter()
    for n_per in range(1, teeth_per_pair + 1):
        for seed in seeds:
            ran.append(seed)
            prob = DEProblem(ctx, n_per, regions)
            rng = np.random.default_rng(seed)
            init = rng.random((max(popsize, 5), prob.dim))

            def f(x):
                return prob.evaluate(x)[0]

            def stop(*_args, **_kw):
                over = time_limit is not None and time.perf_counter() - t0 > time_limit
                return bool(prob.valid_seen) or over

            res = differential_evolution(
                f,
                [(0.0, 1.0)] * prob.dim,
                init=init,
                maxiter=maxiter,
                seed=seed,
                polish=False,
                tol=0.0,
                callback=stop,
                updating="immediate",
            )
            # keep the best few distinct valid designs met during the run (else the best one found)
            pool = sorted(prob.valid_seen, key=lambda v: v[0])[: max(n_candidates, 1)] or [(res.fun, res.x)]
            for _, x in pool:
                val, valid, fit = prob.evaluate(x)
                ratio = global_test(ctx, fit)[1] if valid else 0.0
                pen = prot.penalty(prot.design_area(ctx, regions, fit), ctx.length) if regions else 0.0
                out.append(
                    Candidate(
                        fit,
                        bool(valid),
                        float(ratio),
                        pen,
                        n_per,
                        objective=float(val),
                        seed=seed,
                        extra={
                            "evaluations": prob.evals,
                            "lp_failures": prob.lp_failures,
                            **getattr(prob, "last_terms", {}),
                        },
                    )
                )
            if any(c.valid for c in out):
                return out, ran
            if time_limit is not None and time.perf_counter() - t0 > time_limit:
                return out, ran
    return out, ran
