"""cnc3: the teeth of a candidate sized for the tool before it is verified (docs/design.md section 6.1).

The search and the growth size teeth by tau (>= 2R + C).  A built cnc3 tooth loses C to the clearance and
its footprint corners are rounds of R - C, so a side wall of a tooth w wide keeps w - 2R + C of planar
contact, 2R only when w >= 4R - C (ctx.min_half is half of that).  And the growth deepens teeth in steps, so
a cap can end just inside the shape's surface and touch its pocket's floor on a sliver (joint_l: 2 mm of
a 12 mm tooth).  `tool_sized`:

* widens a tooth's short side to min_half (about its centre, else moved a little in its plane), where the
  tooth stays in its half slab and its pair's separation (and a tooth that lay tau inside the shape stays
  so), else as far towards it as fits (3/4, 1/2, 1/4 of the way); a tooth that cannot be widened is left
  as it is (core.process.cnc3.tooth_problems refuses it under the tool's bound 2R + C;
  search.build_pools proposes no narrower where 4R - C finds no room);
* moves a cap whose part inside the shape is narrower than 2R as built (less the clearance, rounded
  corners): deeper until the cap lies wholly outside the shape (a through tooth), else shallower until
  that part is as wide; the nearest such depth, deeper first.

Algorithm 1 on the rebuilt contacts then judges the candidate as it judges every other (lengths in mm).
"""

from __future__ import annotations

import numpy as np

from core.fabrication.faces import min_width
from core.kinematic_design.grow import GROW_MAX, _slab_ok
from core.kinematic_design.teeth import SEPARATION, DesignContext, TeethBatch, rects_apart

CAP_GRID = 24  # cap samples along each side (cell centres)
CAP_STEPS = 16  # depths tried each way, a quarter of the tooth width apart
SHIFT_DIRS = 8  # in-plane directions a widened tooth may move in
SHIFT_STEPS = (1, 2, 3, 4, 6, 8)  # and how far, x the half width it gains
PARTIAL_GAINS = (0.75, 0.5, 0.25)  # shares of the way to min_half tried where all of it does not fit
CLEAR_CELLS = 0.75  # a cap is outside when every sample is this many cells outside (no sliver between them)


def tool_sized(ctx: DesignContext, b: TeethBatch) -> TeethBatch:
    """A copy of b with every tooth at least 2 ctx.min_half wide and its cap out of the shape or 2R wide
    inside it, where that fits (see module doc); b itself when ctx.min_half is 0 (every process but cnc3)."""
    if ctx.min_half <= 0 or len(b) == 0:
        return b
    out = b.take(np.arange(len(b)))
    for s in range(len(out)):
        _widen(ctx, out, s)
        _move_cap(ctx, out, s)
    return out


def _fitting(ctx: DesignContext, b: TeethBatch, s: int, t: TeethBatch, inside: bool) -> np.ndarray:
    """Per tooth of t (each one replacing tooth s of b): does it keep its half slab and its pair's
    separation, and (inside: tooth s lay tau inside the shape, as the search's teeth do) its vertices 0.98 tau
    inside the shape?  One probe call for all of them."""
    others = np.nonzero((b.pair == b.pair[s]) & (np.arange(len(b)) != s))[0]
    tau = float(ctx.pair_tau[b.pair[s]])
    ok = _slab_ok(ctx, t)
    if len(others):
        ok &= rects_apart(t, np.arange(len(t))[:, None], b, others[None, :], SEPARATION * tau).all(axis=1)
    if inside and ok.any():
        v = ctx.vertices(t.take(np.nonzero(ok)[0]))
        ok[ok] = ctx.probe.contains(v.reshape(-1, 3), margin=0.98 * tau).reshape(len(v), 8).all(axis=1)
    return ok


def _shifts(b: TeethBatch, s: int, more: float) -> np.ndarray:
    """(M, 3) centre moves (mm) to try for tooth s widened by 2 more, shortest first: none, then SHIFT_DIRS
    directions in its plane (from its own axes round) by SHIFT_STEPS times more (away from the junction
    rays or the shape's surface, whichever held it)."""
    ang = np.arange(SHIFT_DIRS) * (2 * np.pi / SHIFT_DIRS)
    dirs = np.cos(ang)[:, None] * b.axis_u[s] + np.sin(ang)[:, None] * b.axis_v[s]
    moves = (np.array(SHIFT_STEPS)[:, None, None] * more * dirs[None]).reshape(-1, 3)
    return np.vstack([np.zeros((1, 3)), moves])


def _widen(ctx: DesignContext, b: TeethBatch, s: int) -> None:
    """Tooth s of b with each half extent at least min_half where some placement fits, else the widest of
    PARTIAL_GAINS of the way there that fits (else unchanged)."""
    tau = float(ctx.pair_tau[b.pair[s]])
    inside = bool(ctx.probe.contains(ctx.vertices(b.take([s])), margin=0.98 * tau).all())
    for name in ("half_u", "half_v"):
        half = float(getattr(b, name)[s])
        if half >= ctx.min_half:
            continue
        for gain in (1.0, *PARTIAL_GAINS):
            want = half + gain * (ctx.min_half - half)
            shifts = _shifts(b, s, want - half)
            t = b.take(np.full(len(shifts), s))
            getattr(t, name)[:] = want
            t.center += shifts
            ok = _fitting(ctx, b, s, t, inside)
            if ok.any():
                k = int(np.argmax(ok))  # the shortest move that fits
                b.center[s], getattr(b, name)[s] = t.center[k], want
                break


def _built_cap(ctx: DesignContext, b: TeethBatch, s: int) -> tuple[np.ndarray, float]:
    """(M, 3) samples (CAP_GRID x CAP_GRID cell centres, mm) of tooth s's cap as built at depth 0: its
    footprint less C/2 on every side, corners rounded to r0 - C/2 (ctx.built = (r0, C)); and the longer
    cell side (mm)."""
    corner, clearance = ctx.built
    hu, hv = b.half_u[s] - clearance / 2, b.half_v[s] - clearance / 2
    rc = max(corner - clearance / 2, 0.0)
    g = (np.arange(CAP_GRID) + 0.5) / CAP_GRID * 2 - 1
    X, Y = (a.reshape(-1) for a in np.meshgrid(g * hu, g * hv, indexing="ij"))
    du, dv = np.maximum(np.abs(X) - (hu - rc), 0.0), np.maximum(np.abs(Y) - (hv - rc), 0.0)
    keep = du**2 + dv**2 <= rc**2
    return b.center[s] + X[keep, None] * b.axis_u[s] + Y[keep, None] * b.axis_v[s], 2 * max(hu, hv) / CAP_GRID


def _cap_ok(ctx: DesignContext, b: TeethBatch, s: int, depths: np.ndarray) -> np.ndarray:
    """Per depth (mm): is tooth s's built cap there wholly outside the shape, wholly inside, or its part
    inside at least 2R = 2 r0 + C wide (the samples' hull, so it errs narrow by up to a cell)?"""
    base, cell = _built_cap(ctx, b, s)
    pts = base[None] + depths[:, None, None] * b.sweep[s]  # (D, M, 3)
    sd = ctx.probe.signed_distance(pts.reshape(-1, 3), cap=2 * cell).reshape(len(depths), -1)
    ok = np.all(sd > CLEAR_CELLS * cell, axis=1) | np.all(sd < 0, axis=1)
    need = 2 * ctx.built[0] + ctx.built[1]
    for k in np.nonzero(~ok)[0]:
        inside = pts[k][sd[k] < 0]
        ok[k] = len(inside) >= 3 and min_width(inside, b.sweep[s]) >= need
    return ok


def _move_cap(ctx: DesignContext, b: TeethBatch, s: int) -> None:
    """Tooth s's depth moved to the nearest one (deeper first) whose cap is fine, if its cap is not."""
    d0 = float(b.depth[s])
    if _cap_ok(ctx, b, s, np.array([d0]))[0]:
        return
    q = 0.5 * ctx.min_half  # a quarter of the tooth width
    for k in range(1, CAP_STEPS + 1):  # most caps are fine within a step or two: no need to probe all
        tries = np.array([d0 + q * k, d0 - q * k])
        t = b.take(np.full(2, s))
        t.depth = tries
        room = _slab_ok(ctx, t) & (tries <= GROW_MAX * ctx.probe.diagonal) & (tries >= ctx.pair_tau[b.pair[s]])
        if not room.any():
            continue
        fine = np.zeros(2, dtype=bool)
        fine[room] = _cap_ok(ctx, b, s, tries[room])
        if fine.any():
            b.depth[s] = tries[int(np.argmax(fine))]
            return
