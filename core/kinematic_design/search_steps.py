"""The kinematic search's steps over one KinematicSearch context (docs/design.md section 4.3).

_design_kinematic (core/kinematic_design/kinematic.py) builds the context, then runs the search (fast
sampling or the paper's DE), and every batch of candidates goes through verify_ranked: the best are
grown (grown_entries), ranked by robustness score and judged by Algorithm 1 on contacts rebuilt from
their teeth (verify_model).  Lengths in mm, areas in mm^2, times in seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from core.kinematic_design import protect as prot
from core.kinematic_design.fingers import PER_PAIR, finger_design, finger_pool, skin_area
from core.kinematic_design.grow import grow_designs, robustness_score, wall_area_inside
from core.kinematic_design.holding_predict import HoldingPredictor
from core.fabrication.holding import holding_key
from core.kinematic_design.search import Candidate, de_search, fast_search, rank_test, thin_pairs
from core.kinematic_design.teeth import DesignContext, model_contacts, model_from_batch
from core.kinematic_design.tool_sizes import tool_sized
from core.kinematics.lp import LPFailure
from core.kinematics.motion import analyze
from core.model.interface import InterfaceModel

MARGIN_STEPS = (1.0, 0.5, 0.25)
FAST_SEEDS = 3
DE_SEEDS = 3
SKIN_FINGERS = 0.2  # skin share of the sliding walls above which a grown design gets a finger variant and ranks last
GROW_CANDIDATES = 2  # how many of the best search candidates are grown and ranked by score
SLAB_CHECK_TOL = 1e-9  # relative to the diagonal: in_half_slab must hold with this margin


@dataclass(frozen=True)
class KinematicOptions:
    """design_kinematic()'s options, checked (its docstring says what each does)."""

    teeth_per_pair: int  # most teeth per neighbouring pair
    seed: int
    mode: str  # "fast" or "de"
    n_candidates: int
    time_limit: float | None  # seconds (DE mode)
    grow: bool
    min_feature: float  # mm
    tau: float | None = None  # mm: the thin rule's tau (--min-thickness); None: 2 % of the diagonal
    tooth_corner: float = 0.0  # mm: the realization's tooth footprint corner radius (cnc3: R - C/2)
    clearance: float = 0.0  # mm: the realization's gap between parts
    min_tooth_width: float = 0.0  # mm: the narrowest tooth kept (cnc3: 4R - C, walls keep 2R of plane)


@dataclass
class KinematicSearch:
    """One kinematic search in progress: its inputs, the tooth-design context, and what it found."""

    opts: KinematicOptions
    ctx: DesignContext  # probe, cone partition, sphere, margins, tooth pools
    regions: list  # protected regions (core.kinematic_design.protect)
    tau0: float  # fabrication thickness (mm)
    graph: list[list[int]]  # the contact graph: neighbouring pairs (0-based)
    inputs: dict[str, Any]  # the record of the inputs (KinematicResult.inputs)
    t_init: float  # wall / CPU seconds of the initialization
    c_init: float
    predictor: HoldingPredictor  # ranks the grown candidates by predicted sliding share
    t1: float = 0.0  # perf_counter / process_time when the search started
    c1: float = 0.0
    found: list[Candidate] = field(default_factory=list)  # every candidate seen, in order
    seeds_tried: list[int] = field(default_factory=list)
    checked: list[tuple[Candidate, InterfaceModel]] = field(default_factory=list)  # verified, best first
    reports: list[dict[str, Any]] = field(default_factory=list)  # their Algorithm 1 reports
    t_kin: float | None = None  # seconds until the first verified candidate (the stage's answer)
    c_kin: float | None = None
    failed_rebuilt: int = 0  # candidates that passed the proxy rank test but failed Algorithm 1


def search_fast(s: KinematicSearch) -> None:
    """Fast mode: batched sampling over FAST_SEEDS seeds until one gives a verified candidate.  Margins
    are relaxed pair by pair inside the search (search.build_pools); the candidates leave those pairs
    out first, and take them (thin teeth) only when that finds no valid design."""
    o, ctx = s.opts, s.ctx
    for seed in [o.seed + k for k in range(FAST_SEEDS)]:
        s.seeds_tried.append(seed)
        ctx.tau = s.tau0
        cands = fast_search(ctx, seed, s.regions, int(o.teeth_per_pair), int(o.n_candidates))
        s.found.extend(cands)
        verify_ranked(s, cands)
        if not s.checked and len(thin_pairs(ctx)):
            cands = fast_search(ctx, seed, s.regions, int(o.teeth_per_pair), int(o.n_candidates), thin=True)
            s.found.extend(cands)
            verify_ranked(s, cands)
        if s.checked:
            break


def search_de(s: KinematicSearch) -> None:
    """DE mode: the paper's differential evolution over DE_SEEDS seeds, the margin tau relaxed by
    MARGIN_STEPS until a candidate is verified; stops searching after opts.time_limit seconds."""
    o, ctx = s.opts, s.ctx
    for step in MARGIN_STEPS:
        ctx.tau = s.tau0 * step
        seeds = [o.seed + k for k in range(DE_SEEDS)]
        left = None if o.time_limit is None else max(float(o.time_limit) - (time.perf_counter() - s.t1), 0.0)
        cands, ran = de_search(ctx, seeds, s.regions, int(o.teeth_per_pair), int(o.n_candidates), time_limit=left)
        s.found.extend(cands)
        s.seeds_tried.extend(ran)
        verify_ranked(s, cands)
        if s.checked:
            break


def verify_ranked(s: KinematicSearch, cands: list[Candidate]) -> None:
    """Grow the best candidates, rank by robustness score, Algorithm 1 on rebuilt contacts, best first;
    a grown design that fails falls back to the search's own teeth; stop at n_candidates verified."""
    o, ctx = s.opts, s.ctx
    ranked = sorted(
        [c for c in cands if c.valid],
        key=lambda c: (int(c.extra.get("thin", 0)), round(c.penalty, 12), -c.sigma_ratio, len(c.batch)),
    )
    top = ranked[: min(max(int(o.n_candidates), 1), GROW_CANDIDATES)] if o.grow else []
    entries = grown_entries(s, top) if top else []
    for e in entries:  # predicted from the model alone (docs/design.md section 15)
        e[0].extra["predicted"] = s.predictor.predict(model_from_batch(ctx, e[0].batch)).as_section()
    # a design whose walls are mostly skins goes after the others: the thin-material rule refuses it;
    # then the larger predicted sliding share (then wider narrowest tooth), then the robustness score
    entries.sort(
        key=lambda e: (
            int(e[0].extra.get("thin", 0)),
            e[0].extra.get("skin_share", 0.0) > SKIN_FINGERS,
            round(e[0].penalty, 12),
            *holding_key(e[0].extra["predicted"]),
            -e[0].extra["score"],
        )
    )
    order = [(g, c) for g, c, _ in entries] + [(c, c) for c in ranked[len(top) :]]
    for g, c in order:
        if len(s.checked) >= o.n_candidates:
            break
        for cand in (g, c) if g is not c else (c,):
            if any(cand is k for k, _ in s.checked):  # both variants of c failed: c is in once
                break
            cand.batch = tool_sized(ctx, cand.batch)  # cnc3: widths and caps for the tool (else as is)
            model = model_from_batch(ctx, cand.batch)
            ok, _why, rep = verify_model(ctx, model)
            cand.extra["verified"] = bool(ok)
            if ok:
                if "sliding_area" not in cand.extra:
                    cand.extra["sliding_area"] = float(wall_area_inside(ctx, cand.batch).sum())
                    cand.extra["score"] = robustness_score(cand.sigma_ratio, cand.extra["sliding_area"])
                cand.extra.setdefault("sliding_area_search", cand.extra["sliding_area"])
                cand.extra["grown"] = cand is not c
                s.checked.append((cand, model))
                s.reports.append(rep)
                if cand is not c:
                    s.found.append(cand)
                if s.t_kin is None:  # the stage's answer is ready; the rest are verified fallbacks
                    s.t_kin = time.perf_counter() - s.t1
                    s.c_kin = time.process_time() - s.c1
                break
            s.failed_rebuilt += 1


def _skin_share(ctx: DesignContext, batch) -> float:
    """Share of the design's sliding wall area inside the shape that is skin (fingers.skin_area)."""
    area = float(wall_area_inside(ctx, batch).sum())
    return float(skin_area(ctx, batch).sum()) / area if area > 0 else 0.0


def grown_entries(s: KinematicSearch, top: list[Candidate]) -> list[tuple[Candidate, Candidate, bool]]:
    """Grow the top candidates (core.kinematic_design.grow); keep a grown design only if it still
    passes the rank test on its in-shape proxies and crosses protected regions no more.  A grown
    design whose sliding walls are more than SKIN_FINGERS skin (fins along a thin wall) also gets a
    finger variant (core.kinematic_design.fingers: pairs with two or more fingers across the wall
    take them instead of their teeth), kept on the same terms.  Entries: (design, its search
    candidate, grown?)."""
    ctx, teeth_per_pair = s.ctx, int(s.opts.teeth_per_pair)
    grown = grow_designs(ctx, [c.batch for c in top], teeth_per_pair, pools=ctx.pools)
    fpools = None  # fingers only where growth left skins (thin walls): elsewhere nothing changes
    out: list[tuple[Candidate, Candidate, bool]] = []
    for c, gb in zip(top, grown):
        area0 = float(wall_area_inside(ctx, c.batch).sum())
        c.extra.update(
            {
                "sliding_area_search": area0,
                "score": robustness_score(c.sigma_ratio, area0),
                "skin_share": _skin_share(ctx, c.batch),
            }
        )
        variants = [(gb, False)]
        skins = _skin_share(ctx, gb)
        if skins > SKIN_FINGERS:
            fpools = finger_pool(ctx, PER_PAIR) if fpools is None else fpools
            fb = finger_design(ctx, gb, fpools, PER_PAIR)
            same = (
                any(
                    e[0].extra.get("fingers")
                    and len(e[0].batch) == len(fb)
                    and np.allclose(e[0].batch.center, fb.center)
                    for e in out
                )
                if fb is not None
                else True
            )
            if not same:  # fingers replace every pair's teeth: two candidates often give one design
                variants.append((fb, True))
        kept = False
        for vb, fingers in variants:
            ok, ratio = rank_test(ctx, vb, in_shape="fast")  # for ranking; Algorithm 1 re-judges exactly
            pen = prot.penalty(prot.design_area(ctx, s.regions, vb), ctx.length) if s.regions else 0.0
            if ok and pen <= c.penalty + 1e-12:
                g = Candidate(vb, True, float(ratio), pen, c.n_per_pair, c.objective, c.seed, dict(c.extra))
                area = float(wall_area_inside(ctx, vb).sum())
                g.extra.update(
                    {
                        "grown": True,
                        "fingers": fingers,
                        "sliding_area": area,
                        "score": robustness_score(ratio, area),
                        "skin_share": skins if not fingers else _skin_share(ctx, vb),
                    }
                )
                out.append((g, c, True))
                kept = True
        if not kept:
            c.extra.update({"grown": False, "sliding_area": area0})
            out.append((c, c, False))
    return out


def candidate_table(found: list[Candidate]) -> list[dict[str, Any]]:
    """One record per candidate seen (KinematicResult.objective["candidates"])."""
    return [
        {
            "valid": c.valid,
            "verified": c.extra.get("verified"),
            "sigma_ratio": c.sigma_ratio,
            "penalty": c.penalty,
            "objective": c.objective,
            "teeth": len(c.batch),
            "teeth_per_pair": c.n_per_pair,
            "seed": c.seed,
            "grown": c.extra.get("grown"),
            "fingers": bool(c.extra.get("fingers")),
            "skin_share": c.extra.get("skin_share"),
            "predicted_sliding_share": c.extra.get("predicted", {}).get("sliding_share"),
            "thin_pairs": int(c.extra.get("thin", 0)),
            "sliding_area": c.extra.get("sliding_area"),
            "score": c.extra.get("score"),
        }
        for c in found
    ]


def verify_model(ctx: DesignContext, model: InterfaceModel) -> tuple[bool, str, dict[str, Any]]:
    """Algorithm 1 on contacts rebuilt from the model's teeth, plus the half-slab check of every tooth."""
    part = ctx.partition
    tol = SLAB_CHECK_TOL * ctx.probe.diagonal  # round-off allowance: base vertices lie exactly on Pi_ij
    pair_tau = {(f.i, f.j): float(ctx.pair_tau[f.index]) for f in ctx.frames}
    for p in model.pairs:
        for t in p.teeth:
            non_owner = p.j if t.owner == p.i else p.i
            verts = p.tooth_vertices(t)
            if not np.all(part.in_half_slab(non_owner, t.owner, verts, tol=tol)):
                return False, f"a tooth of pair {p.i + 1}-{p.j + 1} leaves its half slab", {}
            # and the junction margin: every vertex nearer Pi_ij than any other plane by >= 0.99 tau
            dist = part.plane_distances(non_owner, verts)
            for k, dk in dist.items():
                if k != t.owner and np.any(dk - dist[t.owner] < 0.99 * pair_tau[(p.i, p.j)] - tol):
                    return False, f"a tooth of pair {p.i + 1}-{p.j + 1} comes closer than the margin to a junction", {}
    contacts = model_contacts(ctx, model)
    try:
        rep = analyze(contacts, ctx.n_parts, directions=part.directions, reference=ctx.center, length=ctx.length)
    except LPFailure as exc:  # the solver gave no answer: this candidate is not shown valid
        return False, f"verification LP failed: {exc}", {}
    d = rep.to_dict()
    ok = bool(d["unique_coordinate_motion"]) and d["matches_directions"] is True and d["contacts"]["blocking"] == 0
    return ok, d["reason"], d
