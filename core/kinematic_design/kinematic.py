"""Kinematic design stage: from a shape and K directions to the teeth that lock every deviation.

    result = design_kinematic(shape, directions, max_faces=3, seed=0, mode="fast", protect=None,
                              sphere=None, n_candidates=3, time_limit=None)

Construction (docs/design.md sections 4.1-4.3, "teeth"): cones F_i around the reference-sphere centre C; every
neighbouring pair (i, j) meets on the cone plane Pi_ij and gets up to max_faces teeth, convex prisms
over rectangles in Pi_ij swept into the non-owner's cone (see core.kinematic_design.teeth).  Tooth side walls
contain n_ij and slide (they are the paper's sliding faces, the rectangle's in-plane angle its theta);
caps and the remaining cone plane separate, so no connecting face can block the target motion.

Decisions where the paper is vague:

* Sphere rule (core.model.sphere): C = deepest point near the volume centroid (argmax of
  depth(x) - 0.2 |x - centroid|), R = 0.5 depth(C); an override must fit inside the shape.  With
  protected regions and no override, the C among the rule's best grid points (depth >= 0.7 of the
  best) whose bare cone faces cross the regions least is used (moving C is the only way to move
  the cone-plane cuts).
* Junction rule: where three or more cones meet (the junction rays) the interface stays the plain
  cone faces.  Every tooth keeps a margin tau (2 % of the bounding-box diagonal, the fabrication
  thickness) from every other cone plane of the part it pokes into: its base rectangle is shrunk and
  its depth clipped until all 8 vertices lie in the half slab with that margin, which is exact for a
  convex prism.  Teeth of one pair keep 1.02 tau apart; teeth of different pairs live in disjoint half
  slabs.  So loops never meet at junctions, and tiling holds by construction.
* Fabrication thickness by construction: tau is also the realization's minimum wall (issue 4: thickness
  >= 2 % of the bbox diagonal; core.realize.teeth.thin_reasons).  Teeth are proposed and fitted with
  width >= 1.02 tau (half extents >= 0.51 tau; normal proposals 1.2 tau), depth >= tau, the margin tau
  to third cone planes and 1.02 tau between teeth of a pair, and growth only enlarges them.
* Buildability in the search: all 8 vertices >= tau inside the shape, all 16 wall-proxy corners >= tau / 2
  inside (so every proxy corner is a point of the realized contact).  A pair where no tooth fits with
  tau (after tight proposals, search.build_pools) has its margin relaxed to tau / 2, then tau / 4 (fast
  mode: pair by pair, still trying width and depth >= tau first; DE: globally).  Fast mode leaves such
  pairs plain (separating cone faces) whenever the other pairs lock the motion (search.pairs_rigid and
  Algorithm 1), and takes their teeth only as a fallback: then result.thin["fallback"] is True, the
  reason says how many teeth make walls thinner than tau, and thin["pairs_relaxed_used"] names their
  pairs.  "margin" is the smallest margin of the pairs the returned design has teeth on; every pair's
  is in objective["pair_margins"].
* Contact graph rigidity: any design whose contacts are sliding or separating under the target
  motion also admits every motion that rescales the edges t_i - t_j (a "parallel redrawing"); if the
  contact graph of the directions allows one (e.g. directions at the 8 corners of a cube, whose hull
  has square faces), no design can be unique and the request fails with that reason, before searching.
* The returned report is Algorithm 1 (core.kinematics.motion.analyze) on point contacts REBUILT from
  the returned teeth geometry: wall proxies, cap centres inside the shape, cone-plane points.
  A pair may end up without teeth (its face too thin for one, or DE left it out): it stays a plain,
  separating cone face, and the other pairs must lock the motion on their own (Algorithm 1 decides).
* max_faces counts teeth per pair (each has 4 sliding walls).  In fast mode one tooth per pair is a
  prismatic joint, so the search almost always stops at n = 1; n is raised only when no candidate has
  full rank.
* Long sliding walls (grow=True, the default; core.kinematic_design.grow): the GROW_CANDIDATES best
  valid candidates of the search are grown -- each tooth's rectangle and depth enlarged by coordinate
  ascent on its sliding wall area inside the shape, still in its half slab with the junction margin,
  possibly reaching beyond the shape as a ridge (then its proxies are the wall points >= tau / 2 inside
  the shape) -- and given more teeth from the search's pools, up to max_faces per pair, where they fit
  without overlap.  Candidates are ranked by (protected-region penalty, predicted holding,
  -robustness score): predicted holding = core.fabrication.holding.holding_key on the sliding share and
  narrowest tooth predicted from the model (core.kinematic_design.holding_predict), score =
  min(sigma_ratio / 0.02, 1) x sliding wall area inside the shape (grow.robustness_score); a grown
  design is returned only if Algorithm 1 on its rebuilt contacts passes, else the search's own teeth.
  Where growth lays fins along a thin wall (skins: more than SKIN_FINGERS of the sliding walls have
  less than tau of material behind them, core.kinematic_design.fingers.skin_area), the design gets a
  finger variant (ridges across the wall) and such skinny designs rank after the others, since the
  thin-material rule refuses them (docs/design.md section 15).
  objective["sliding_area"] reports the winner's wall area inside the shape (mm^2, sampled estimate),
  objective["sliding_area_search"] the same for the teeth before growing.

Timings (seconds, in process): "init" = shape probe, reference sphere, cone partition, arcs and ray
stretches; "kinematic" = the search plus Algorithm 1 on the returned model (what a recompute waits
for); "candidates" = Algorithm 1 on the fallback candidates, done after the best one is ready;
"init_cpu" / "kinematic_cpu" = the same as process CPU time (the wall times include waiting on a
busy machine).

Bad input raises InputError; a request that cannot be met returns valid=False with a reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from core.kinematic_design import protect as prot
from core.kinematic_design.presets import preset_directions
from core.kinematic_design.fingers import finger_design, finger_pool, skin_area
from core.kinematic_design.grow import grow_designs, robustness_score, wall_area_inside
from core.kinematic_design.holding_predict import HoldingPredictor
from core.fabrication.holding import holding_key
from core.kinematic_design.search import Candidate, de_search, fast_search, rank_test, thin_pairs
from core.kinematic_design.teeth import DesignContext, interface_faces, model_contacts, model_from_batch, thin_teeth
from core.errors import InputError
from core.kinematics.lp import LPFailure
from core.kinematics.motion import analyze
from core.model.cones import ConePartition, cone_partition
from core.model.rigidity import translation_dof
from core.model.interface import InterfaceModel, ReferenceSphere
from core.model.shape_probe import ShapeProbe
from core.model import sphere as sphere_rule
from core.versions import versions

TAU_FRACTION = 0.02  # fabrication thickness: 2 % of the bounding-box diagonal
MARGIN_STEPS = (1.0, 0.5, 0.25)
FAST_SEEDS = 3
DE_SEEDS = 3
REPORT_GRID = 16  # wall grid for the reported sliding area
SKIN_FINGERS = 0.2  # skin share of the sliding walls above which a grown design gets a finger variant and ranks last
GROW_CANDIDATES = 2  # how many of the best search candidates are grown and ranked by score
SLAB_CHECK_TOL = 1e-9  # relative to the diagonal: in_half_slab must hold with this margin


@dataclass
class KinematicResult:
    """Outcome of the kinematic stage; plain data, JSON round trip with to_dict / from_dict."""

    valid: bool
    reason: str
    model: InterfaceModel | None
    candidates: list[InterfaceModel]
    report: dict[str, Any] | None
    candidate_reports: list[dict[str, Any]]
    objective: dict[str, Any]
    seeds: list[int]
    timings: dict[str, float]
    mode: str
    max_faces: int
    margin: float | None
    contact_graph: list[list[int]]
    protected: dict[str, Any]
    inputs: dict[str, Any] = field(default_factory=dict)
    thin: dict[str, Any] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.valid

    def to_dict(self) -> dict[str, Any]:
        return {
            "stage": "kinematic",
            "valid": bool(self.valid),
            "reason": self.reason,
            "inputs": self.inputs,
            "mode": self.mode,
            "max_faces": self.max_faces,
            "margin": self.margin,
            "contact_graph": self.contact_graph,
            "model": None if self.model is None else self.model.to_dict(),
            "faces": [] if self.model is None else interface_faces(self.model),
            "candidates": [m.to_dict() for m in self.candidates],
            "report": self.report,
            "candidate_reports": self.candidate_reports,
            "objective": self.objective,
            "seeds": list(self.seeds),
            "timings": dict(self.timings),
            "protected": self.protected,
            "thin": self.thin,
            "versions": versions(("numpy", "scipy")),
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "KinematicResult":
        cands = [InterfaceModel.from_dict(m) for m in d.get("candidates", [])]
        model = None if d.get("model") is None else InterfaceModel.from_dict(d["model"])
        if model is not None and cands and d["candidates"][0] == d["model"]:
            model = cands[0]  # keep "the best model is the first candidate" as one object
        return KinematicResult(
            valid=bool(d["valid"]),
            reason=d["reason"],
            model=model,
            candidates=cands,
            report=d.get("report"),
            candidate_reports=list(d.get("candidate_reports", [])),
            objective=dict(d.get("objective", {})),
            seeds=list(d.get("seeds", [])),
            timings=dict(d.get("timings", {})),
            mode=d.get("mode", "fast"),
            max_faces=int(d.get("max_faces", 3)),
            margin=d.get("margin"),
            contact_graph=[list(p) for p in d.get("contact_graph", [])],
            protected=dict(d.get("protected", {})),
            inputs=dict(d.get("inputs", {})),
            thin=dict(d.get("thin", {})),
        )


# --------------------------------------------------------------------------- input handling
def _directions(directions) -> np.ndarray:
    if isinstance(directions, (str, int, np.integer)) and not isinstance(directions, bool):
        return preset_directions(directions)
    try:
        d = np.asarray(directions, dtype=float)
    except (TypeError, ValueError):
        raise InputError("directions must be a list of [x, y, z] triples or a preset name") from None
    return d


def _sphere_override(sphere) -> tuple[Any, Any]:
    if sphere is None:
        return None, None
    if isinstance(sphere, ReferenceSphere):
        return sphere.center, sphere.radius
    if isinstance(sphere, dict):
        if "center" not in sphere:
            raise InputError('sphere override must give "center" (and optionally "radius")')
        return sphere["center"], sphere.get("radius")
    if isinstance(sphere, (tuple, list)) and len(sphere) == 2 and np.ndim(sphere[0]) == 1:
        return sphere[0], sphere[1]
    if np.ndim(sphere) == 1 and len(sphere) == 3:
        return sphere, None
    raise InputError(
        "sphere override: give a ReferenceSphere, {'center': [x, y, z], 'radius': r}, "
        "(center, radius) or a centre [x, y, z]"
    )


def _choose_centre(probe: ShapeProbe, regions, directions) -> ReferenceSphere:
    """With protected regions: the rule's near-best centre whose bare cone faces cross them least."""
    best = sphere_rule.reference_sphere(probe)
    if not regions:
        return best
    pts, _ = sphere_rule.candidate_centres(probe)
    depth = sphere_rule.inscribed_depth(probe, pts)
    top = depth.max()
    cands = [best.center] + [p for p, dp in zip(pts, depth) if dp >= 0.7 * top][:40]
    base = cone_partition(directions, best.center)  # the contact graph does not depend on the centre
    scored = []
    for idx, c in enumerate(cands):
        r = sphere_rule.RADIUS_FRACTION * float(sphere_rule.inscribed_depth(probe, np.asarray(c)[None])[0])
        part = ConePartition(base.directions, np.asarray(c, dtype=float), list(base.pairs))
        ctx = _BareContext(probe, part, ReferenceSphere(c, r))
        area = sum(prot.plane_area(ctx, regions, p) for p in range(len(part.pairs)))
        scored.append((float(np.sum(area)), idx, ReferenceSphere(c, r)))
    scored.sort(key=lambda s: (s[0], s[1]))
    return scored[0][2]


class _BareContext:
    """Just enough of DesignContext for plane_area (no ray casts)."""

    def __init__(self, probe, partition, sphere):
        from core.model.cones import boundary_arc

        self.probe, self.partition, self.center, self.n_parts = probe, partition, sphere.center, partition.n_parts
        self.frames = []
        for i, j in partition.pairs:
            u, v, _, _ = boundary_arc(partition, i, j)
            self.frames.append(type("F", (), {"i": i, "j": j, "u": u, "v": v, "normal": partition.pair_normal(i, j)}))


def _user_tau(tau) -> float:
    """The user's tau (mm), refused unless finite and > 0."""
    if not np.isfinite(tau) or tau <= 0:
        raise InputError(f"tau must be a finite length > 0 mm, got {tau!r}")
    return float(tau)


# --------------------------------------------------------------------------- main entry
def design_kinematic(
    shape,
    directions,
    *,
    max_faces: int = 3,
    seed: int = 0,
    mode: str = "fast",
    protect=None,
    sphere=None,
    n_candidates: int = 3,
    time_limit: float | None = None,
    grow: bool = True,
    min_feature: float = 0.0,
    tau: float | None = None,
) -> KinematicResult:
    """Design the interface teeth of a coordinate-motion assembly (see module docstring).

    shape:      build123d Solid, ShapeProbe, or (vertices, faces) of a closed mesh (mm).
    directions: (K, 3) disassembly directions (magnitudes allowed) or a preset name / integer K.
    max_faces:  most teeth per neighbouring pair (each tooth has 4 sliding walls).
    seed:       base seed; results are deterministic per seed.
    mode:       "fast" (batched sampling, default) or "de" (the paper's differential evolution).
    protect:    protected regions (see core.kinematic_design.protect.parse_regions).
    sphere:     reference-sphere override (ReferenceSphere, {"center", "radius"}, (c, r) or c).
    n_candidates: how many valid candidates to return, best first.
    time_limit: seconds after which the DE mode stops searching (None: no limit; fast mode ignores it).
    grow:       grow the teeth of the best candidates into long sliding walls and add teeth up to
                max_faces per pair (core.kinematic_design.grow); False returns the search's own teeth.
    min_feature: mm; the fabrication thickness tau becomes max(2 % of the diagonal, min_feature), so tooth
                widths, depths, the spacing between teeth of a pair and the junction margins all keep it
                (a fabrication process's bound, e.g. cnc3: 2 R + C for a tool of radius R; 0: the default).
    tau:        mm; the thin-material rule's tau (--min-thickness) the walls keep instead of 2 % of the
                diagonal (None: 2 %), so the search sizes for the rule the final parts are judged by.
    """
    # BLAS threads: on a busy 2-core machine multithreaded OpenBLAS made one 1000 x 84 SVD take 1.8 s
    # instead of 3 ms; every matrix here is small, so one thread is always faster.
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _design_kinematic(
            shape,
            directions,
            max_faces=max_faces,
            seed=seed,
            mode=mode,
            protect=protect,
            sphere=sphere,
            n_candidates=n_candidates,
            time_limit=time_limit,
            grow=grow,
            min_feature=min_feature,
            tau=tau,
        )


def _design_kinematic(
    shape, directions, *, max_faces, seed, mode, protect, sphere, n_candidates, time_limit, grow, min_feature, tau
) -> KinematicResult:
    t0 = time.perf_counter()
    c0 = time.process_time()
    if mode not in ("fast", "de"):
        raise InputError(f"unknown mode {mode!r}; use 'fast' or 'de'")
    if not isinstance(max_faces, (int, np.integer)) or isinstance(max_faces, bool) or max_faces < 1:
        raise InputError(f"max_faces must be a positive integer, got {max_faces!r}")
    if not isinstance(n_candidates, (int, np.integer)) or n_candidates < 1:
        raise InputError(f"n_candidates must be a positive integer, got {n_candidates!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if not np.isfinite(min_feature) or min_feature < 0:
        raise InputError(f"min_feature must be a finite length >= 0 mm, got {min_feature!r}")
    d = _directions(directions)
    from core.model.cones import check_directions

    d = check_directions(d)
    probe = ShapeProbe.from_any(shape)
    regions = prot.parse_regions(protect, probe.diagonal)
    center, radius = _sphere_override(sphere)
    if center is not None:
        ref = sphere_rule.reference_sphere(probe, center, radius)
    else:
        ref = _choose_centre(probe, regions, d)
    partition = cone_partition(d, ref.center)
    tau0 = max(TAU_FRACTION * probe.diagonal if tau is None else _user_tau(tau), float(min_feature))
    graph = [[i, j] for i, j in partition.pairs]
    inputs = {
        "directions": d.tolist(),
        "sphere": ref.to_dict(),
        "protect": [r.to_dict() for r in regions],
        "seed": int(seed),
        "n_candidates": int(n_candidates),
        "grow": bool(grow),
        "shape": probe.to_dict(),
    }
    if min_feature > 0:
        inputs["min_feature"] = float(min_feature)
    if tau is not None:
        inputs["tau"] = float(tau)
    ctx = DesignContext(probe, partition, ref, tau0)  # arcs, ray exits: part of initialization
    ctx.build_sd_grid()  # sampled signed distance for the tooth growth
    predictor = HoldingPredictor(probe)  # ranks the grown candidates by predicted sliding share
    t_init = time.perf_counter() - t0
    c_init = time.process_time() - c0

    c_kin = None

    def result(
        valid,
        reason,
        model=None,
        cands=(),
        report=None,
        creports=(),
        objective=None,
        seeds=(),
        t_kin=0.0,
        margin=None,
        protected=None,
        t_all=None,
        thin=None,
    ) -> KinematicResult:
        timings = {
            "init": t_init,
            "kinematic": t_kin,
            "candidates": max(t_all - t_kin, 0.0) if t_all else 0.0,
            "init_cpu": c_init,
            "kinematic_cpu": c_kin if c_kin is not None else 0.0,
        }
        return KinematicResult(
            valid,
            reason,
            model,
            list(cands),
            report,
            list(creports),
            objective or {},
            list(seeds),
            timings,
            mode,
            int(max_faces),
            margin,
            graph,
            protected or {"areas": [], "total": 0.0, "crossing": False},
            inputs,
            thin or {},
        )

    dof = translation_dof(partition.directions, partition.pairs)
    if dof != 1:
        return result(
            False,
            f"impossible: the contact graph of these directions is flexible ({dof} independent "
            "translation motions keep every neighbour pair sliding along its own direction "
            "difference), so no interface can make the motion unique; avoid 4 or more coplanar "
            "directions on a face of their convex hull",
        )
    t1 = time.perf_counter()
    c1 = time.process_time()
    found: list[Candidate] = []
    seeds_tried: list[int] = []
    margin = None
    checked: list[tuple[Candidate, InterfaceModel]] = []
    reports: list[dict[str, Any]] = []
    t_kin = None
    failed_rebuilt = 0

    def skin_share(batch) -> float:
        """Share of the design's sliding wall area inside the shape that is skin (fingers.skin_area)."""
        area = float(wall_area_inside(ctx, batch).sum())
        return float(skin_area(ctx, batch).sum()) / area if area > 0 else 0.0

    def grown_entries(top: list[Candidate]) -> list[tuple[Candidate, Any, bool]]:
        """Grow the top candidates (core.kinematic_design.grow); keep a grown design only if it still
        passes the rank test on its in-shape proxies and crosses protected regions no more.  A grown
        design whose sliding walls are more than SKIN_FINGERS skin (fins along a thin wall) also gets a
        finger variant (core.kinematic_design.fingers: pairs with two or more fingers across the wall
        take them instead of their teeth), kept on the same terms."""
        grown = grow_designs(ctx, [c.batch for c in top], int(max_faces), pools=getattr(ctx, "pools", None))
        fpools = None  # fingers only where growth left skins (thin walls): elsewhere nothing changes
        out = []
        for c, gb in zip(top, grown):
            area0 = float(wall_area_inside(ctx, c.batch).sum())
            c.extra.update(
                {
                    "sliding_area_search": area0,
                    "score": robustness_score(c.sigma_ratio, area0),
                    "skin_share": skin_share(c.batch),
                }
            )
            variants = [(gb, False)]
            skins = skin_share(gb)
            if skins > SKIN_FINGERS:
                fpools = finger_pool(ctx, int(max_faces)) if fpools is None else fpools
                fb = finger_design(ctx, gb, fpools, int(max_faces))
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
                pen = prot.penalty(prot.design_area(ctx, regions, vb), ctx.length) if regions else 0.0
                if ok and pen <= c.penalty + 1e-12:
                    g = Candidate(vb, True, float(ratio), pen, c.n_per_pair, c.objective, c.seed, dict(c.extra))
                    area = float(wall_area_inside(ctx, vb).sum())
                    g.extra.update(
                        {
                            "grown": True,
                            "fingers": fingers,
                            "sliding_area": area,
                            "score": robustness_score(ratio, area),
                            "skin_share": skins if not fingers else skin_share(vb),
                        }
                    )
                    out.append((g, c, True))
                    kept = True
            if not kept:
                c.extra.update({"grown": False, "sliding_area": area0})
                out.append((c, c, False))
        return out

    def verify_ranked(cands: list[Candidate]) -> None:
        """Grow the best candidates, rank by robustness score, Algorithm 1 on rebuilt contacts, best first;
        a grown design that fails falls back to the search's own teeth; stop at n_candidates verified."""
        nonlocal t_kin, c_kin, failed_rebuilt
        ranked = sorted(
            [c for c in cands if c.valid],
            key=lambda c: (int(c.extra.get("thin", 0)), round(c.penalty, 12), -c.sigma_ratio, len(c.batch)),
        )
        top = ranked[: min(max(int(n_candidates), 1), GROW_CANDIDATES)] if grow else []
        entries = grown_entries(top) if top else []
        for e in entries:  # predicted from the model alone (docs/design.md section 15)
            e[0].extra["predicted"] = predictor.predict(model_from_batch(ctx, e[0].batch)).as_section()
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
            if len(checked) >= n_candidates:
                break
            for cand in (g, c) if g is not c else (c,):
                if any(cand is k for k, _ in checked):  # both variants of c failed: c is in once
                    break
                model = model_from_batch(ctx, cand.batch)
                ok, _why, rep = verify_model(ctx, model)
                cand.extra["verified"] = bool(ok)
                if ok:
                    if "sliding_area" not in cand.extra:
                        cand.extra["sliding_area"] = float(wall_area_inside(ctx, cand.batch).sum())
                        cand.extra["score"] = robustness_score(cand.sigma_ratio, cand.extra["sliding_area"])
                    cand.extra.setdefault("sliding_area_search", cand.extra["sliding_area"])
                    cand.extra["grown"] = cand is not c
                    checked.append((cand, model))
                    reports.append(rep)
                    found.append(cand) if cand is not c else None
                    if t_kin is None:  # the stage's answer is ready; the rest are verified fallbacks
                        t_kin = time.perf_counter() - t1
                        c_kin = time.process_time() - c1
                    break
                failed_rebuilt += 1

    if mode == "fast":
        # margins are relaxed pair by pair inside the search (see search.build_pools); the candidates
        # leave those pairs out first, and take them (thin teeth) only when that finds no valid design
        for s in [seed + k for k in range(FAST_SEEDS)]:
            seeds_tried.append(s)
            ctx.tau = tau0
            cands = fast_search(ctx, s, regions, int(max_faces), int(n_candidates))
            found.extend(cands)
            verify_ranked(cands)
            if not checked and len(thin_pairs(ctx)):
                cands = fast_search(ctx, s, regions, int(max_faces), int(n_candidates), thin=True)
                found.extend(cands)
                verify_ranked(cands)
            if checked:
                break
    else:
        for step in MARGIN_STEPS:
            ctx.tau = tau0 * step
            seeds = [seed + k for k in range(DE_SEEDS)]
            left = None if time_limit is None else max(float(time_limit) - (time.perf_counter() - t1), 0.0)
            cands, ran = de_search(ctx, seeds, regions, int(max_faces), int(n_candidates), time_limit=left)
            found.extend(cands)
            seeds_tried.extend(ran)
            verify_ranked(cands)
            if checked:
                break
    if checked:  # the smallest margin of the pairs the chosen design has teeth on
        used = np.unique(checked[0][0].batch.pair)
        margin = float(ctx.pair_tau[used].min()) if len(used) else float(tau0)
    t_all = time.perf_counter() - t1
    if t_kin is None:
        t_kin = t_all
        c_kin = time.process_time() - c1
    objective = {
        "candidates": [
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
    }
    if not checked:
        empty = _unfit_pairs(ctx, found)
        why = "no valid design found"
        if failed_rebuilt:
            why += (
                f": {failed_rebuilt} candidate(s) passed the proxy rank test but failed Algorithm 1 on the "
                "rebuilt contacts"
            )
        elif empty:
            why += (
                f": no buildable tooth fits between parts {', '.join(f'{i + 1}-{j + 1}' for i, j in empty)} "
                "(their cone face is too thin inside the shape); try other directions, a different sphere "
                "centre or more faces"
            )
        else:
            why += f" with up to {max_faces} teeth per pair over seeds {seeds_tried}; raise max_faces or the seeds"
        return result(False, why, objective=objective, seeds=seeds_tried, t_kin=t_kin, margin=margin)
    best, model = checked[0]
    areas = prot.design_area(ctx, regions, best.batch) if regions else np.zeros(0)
    protected = {
        "areas": [float(a) for a in areas],
        "total": float(np.sum(areas)),
        "crossing": bool(np.sum(areas) > 0),
        "unit": "mm^2",
        "penalty": prot.penalty(areas, ctx.length),
    }
    objective.update(
        {
            k: best.extra[k]
            for k in ("E", "rank_deficiency", "violation", "evaluations", "lp_failures")
            if k in best.extra
        }
    )
    objective.update(
        {
            "pair_margins": {f"{f.i + 1}-{f.j + 1}": float(ctx.pair_tau[f.index]) for f in ctx.frames},
            "sigma_ratio": best.sigma_ratio,
            "penalty": best.penalty,
            "objective": best.objective,
            "teeth": len(best.batch),
            "teeth_per_pair": best.n_per_pair,
            "max_teeth_per_pair": int(np.bincount(best.batch.pair).max()) if len(best.batch) else 0,
            "grown": bool(best.extra.get("grown")),
            "fingers": bool(best.extra.get("fingers")),
            # reported on a finer wall grid than the ranking used (after the answer was ready)
            "sliding_area": float(wall_area_inside(ctx, best.batch, grid=REPORT_GRID).sum()),
            "sliding_area_ranking": best.extra.get("sliding_area"),
            "sliding_area_search": best.extra.get("sliding_area_search"),
            "sliding_area_unit": "mm^2 (tooth walls inside the shape, sampled estimate)",
            "score": best.extra.get("score"),
        }
    )
    reason = "valid: unique coordinate motion along the requested directions (Algorithm 1 on rebuilt contacts)"
    n_thin = int(thin_teeth(ctx, best.batch, tau0).sum())
    if margin is not None and margin < tau0:
        reason += f"; tooth margin relaxed to {margin:.3g} mm (below the fabrication thickness {tau0:.3g} mm)"
    if n_thin:
        reason += (
            f"; {n_thin} tooth/teeth make walls thinner than {tau0:.3g} mm (no valid design without them was found)"
        )
    relaxed = set(thin_pairs(ctx).tolist())
    thin = {
        "tau": float(tau0),
        "teeth": n_thin,
        "fallback": bool(best.extra.get("thin")) or n_thin > 0,
        "pairs_relaxed": [[ctx.frames[p].i + 1, ctx.frames[p].j + 1] for p in sorted(relaxed)],
        "pairs_relaxed_used": [
            [ctx.frames[p].i + 1, ctx.frames[p].j + 1] for p in sorted(relaxed) if np.any(best.batch.pair == p)
        ],
        "rule": "a tooth is thin when its width or depth < 0.98 tau, it comes nearer than 0.96 tau to a "
        "third part's cone plane, or its footprint nearer than tau to another tooth of its pair "
        "(core.realize.teeth.thin_reasons); teeth are built to keep tau, pairs where none fits "
        "are left plain unless no valid design exists without them",
    }
    return result(
        True,
        reason,
        model,
        [m for _, m in checked],
        reports[0],
        reports,
        objective,
        seeds_tried,
        t_kin,
        margin,
        protected,
        t_all,
        thin,
    )


def _unfit_pairs(ctx, found: list[Candidate]) -> list[tuple[int, int]]:
    """Pairs in which no buildable tooth was found (fast mode: empty pools; DE: no candidate used them)."""
    if ctx is None:
        return []
    pools = getattr(ctx, "pools", None)
    if pools is not None:
        return [(f.i, f.j) for f in ctx.frames if pools[f.index] is None or len(pools[f.index]) == 0]
    if not found:
        return []
    used = set()
    for c in found:
        used.update(int(p) for p in c.batch.pair)
    return [(f.i, f.j) for f in ctx.frames if f.index not in used]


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


def verify_result_model(shape, model: InterfaceModel) -> dict[str, Any]:
    """Re-run the rebuilt-contact verification on a stored model (e.g. after from_dict)."""
    probe = ShapeProbe.from_any(shape)
    part = cone_partition(model.directions, model.sphere.center)
    ctx = DesignContext(probe, part, model.sphere, 0.0, n_arc_samples=3)  # margins are not re-imposed
    return verify_model(ctx, model)[2]
