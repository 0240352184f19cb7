"""Kinematic design stage: from a shape and K directions to the teeth that lock every deviation.

    result = design_kinematic(shape, directions, teeth_per_pair=3, seed=0, mode="fast", protect=None,
                              sphere=None, n_candidates=3, time_limit=None)

Construction (docs/design.md sections 4.1-4.3, "teeth"): cones F_i around the reference-sphere centre C; every
neighbouring pair (i, j) meets on the cone plane Pi_ij and gets up to teeth_per_pair teeth, convex prisms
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
* teeth_per_pair counts teeth per pair (each has 4 sliding walls).  In fast mode one tooth per pair is a
  prismatic joint, so the search almost always stops at n = 1; n is raised only when no candidate has
  full rank.
* Long sliding walls (grow=True, the default; core.kinematic_design.grow): the GROW_CANDIDATES best
  valid candidates of the search are grown -- each tooth's rectangle and depth enlarged by coordinate
  ascent on its sliding wall area inside the shape, still in its half slab with the junction margin,
  possibly reaching beyond the shape as a ridge (then its proxies are the wall points >= tau / 2 inside
  the shape) -- and given more teeth from the search's pools, up to teeth_per_pair of them, where they fit
  without overlap.  Candidates are ranked by (protected-region penalty, predicted holding,
  -robustness score): predicted holding = core.fabrication.holding.holding_key on the sliding share and
  narrowest tooth predicted from the model (core.kinematic_design.holding_predict), score =
  min(sigma_ratio / 0.02, 1) x sliding wall area inside the shape (grow.robustness_score); a grown
  design is returned only if Algorithm 1 on its rebuilt contacts passes, else the search's own teeth.
  Where growth lays fins along a thin wall (skins: more than SKIN_FINGERS of the sliding walls have
  less than tau of material behind them, core.kinematic_design.fingers.skin_area), the design gets a
  finger variant (ridges across the wall, up to fingers.PER_PAIR a pair whatever teeth_per_pair) and such
  skinny designs rank after the others, since the thin-material rule refuses them (docs/design.md section 15).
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
from core.kinematic_design.grow import wall_area_inside
from core.kinematic_design.holding_predict import HoldingPredictor
from core.kinematic_design.search import Candidate, thin_pairs
from core.kinematic_design.search_steps import (
    KinematicOptions,
    KinematicSearch,
    candidate_table,
    search_de,
    search_fast,
    verify_model,
)
from core.kinematic_design.teeth import DesignContext, interface_faces, thin_teeth
from core import api_args
from core.errors import InputError
from core.model.cones import ConePartition, cone_partition
from core.model.rigidity import translation_dof
from core.model.interface import InterfaceModel, ReferenceSphere
from core.model.shape_probe import ShapeProbe
from core.model import sphere as sphere_rule
from core.versions import versions

TAU_FRACTION = 0.02  # fabrication thickness: 2 % of the bounding-box diagonal
REPORT_GRID = 16  # wall grid for the reported sliding area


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
    teeth_per_pair: int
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
            "teeth_per_pair": self.teeth_per_pair,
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
            teeth_per_pair=int(d.get("teeth_per_pair", d.get("max_faces", 3))),  # max_faces: records before 0.5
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
    teeth_per_pair: int = 3,
    seed: int = 0,
    mode: str = "fast",
    protect=None,
    sphere=None,
    n_candidates: int = 3,
    time_limit: float | None = None,
    grow: bool = True,
    min_feature: float = 0.0,
    tau: float | None = None,
    tooth_corner: float = 0.0,
    clearance: float = 0.0,
    min_tooth_width: float = 0.0,
) -> KinematicResult:
    """Design the interface teeth of a coordinate-motion assembly (see module docstring).

    shape:      build123d Solid, ShapeProbe, or (vertices, faces) of a closed mesh (mm).
    directions: (K, 3) disassembly directions (magnitudes allowed) or a preset name / integer K.
    teeth_per_pair:  most teeth per neighbouring pair (each tooth has 4 sliding walls).
    seed:       base seed; results are deterministic per seed.
    mode:       "fast" (batched sampling, default) or "de" (the paper's differential evolution).
    protect:    protected regions (see core.kinematic_design.protect.parse_regions).
    sphere:     reference-sphere override (ReferenceSphere, {"center", "radius"}, (c, r) or c).
    n_candidates: how many valid candidates to return, best first.
    time_limit: seconds after which the DE mode stops searching (None: no limit; fast mode ignores it).
    grow:       grow the teeth of the best candidates into long sliding walls and add teeth up to
                teeth_per_pair per pair (core.kinematic_design.grow); False returns the search's own teeth.
    min_feature: mm; the fabrication thickness tau becomes max(2 % of the diagonal, min_feature), so tooth
                widths, depths, the spacing between teeth of a pair and the junction margins all keep it
                (a fabrication process's bound, e.g. cnc3: 2 R + C for a tool of radius R; 0: the default).
    tau:        mm; the thin-material rule's tau (--min-thickness) the walls keep instead of 2 % of the
                diagonal (None: 2 %), so the search sizes for the rule the final parts are judged by.
    tooth_corner, clearance: mm; what the realization will do to the teeth (corner radius of their
                footprints, e.g. cnc3's R - C/2; the gap), so the predicted holding that ranks the grown
                candidates is that of the built parts (core.kinematic_design.holding_predict).
    min_tooth_width: mm; > 0 sizes every verified candidate's teeth for a tool (cnc3: 4R - C, so each side
                wall keeps 2R of planar contact between its corner rounds; a cap lies wholly out of the
                shape or keeps 2R inside it; core.kinematic_design.tool_sizes); 0: tau alone.
    """
    # BLAS threads: on a busy 2-core machine multithreaded OpenBLAS made one 1000 x 84 SVD take 1.8 s
    # instead of 3 ms; every matrix here is small, so one thread is always faster.
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _design_kinematic(
            shape,
            directions,
            teeth_per_pair=teeth_per_pair,
            seed=seed,
            mode=mode,
            protect=protect,
            sphere=sphere,
            n_candidates=n_candidates,
            time_limit=time_limit,
            grow=grow,
            min_feature=min_feature,
            tau=tau,
            built=(tooth_corner, clearance, min_tooth_width),
        )


def _design_kinematic(
    shape,
    directions,
    *,
    teeth_per_pair,
    seed,
    mode,
    protect,
    sphere,
    n_candidates,
    time_limit,
    grow,
    min_feature,
    tau,
    built,
) -> KinematicResult:
    """design_kinematic's steps (one BLAS thread): the options checked, the search context built, the
    contact graph's rigidity checked, the fast or DE search run, its best verified candidate reported."""
    t0 = time.perf_counter()
    c0 = time.process_time()
    opts = _checked_options(teeth_per_pair, seed, mode, n_candidates, time_limit, grow, min_feature, tau, built)
    s = start_search(shape, directions, protect, sphere, opts, t0, c0)
    partition = s.ctx.partition
    dof = translation_dof(partition.directions, partition.pairs)
    if dof != 1:
        return _result(
            s,
            False,
            f"impossible: the contact graph of these directions is flexible ({dof} independent "
            "translation motions keep every neighbour pair sliding along its own direction "
            "difference), so no interface can make the motion unique; avoid 4 or more coplanar "
            "directions on a face of their convex hull",
        )
    s.t1 = time.perf_counter()
    s.c1 = time.process_time()
    if opts.mode == "fast":
        search_fast(s)
    else:
        search_de(s)
    margin = None
    if s.checked:  # the smallest margin of the pairs the chosen design has teeth on
        used = np.unique(s.checked[0][0].batch.pair)
        margin = float(s.ctx.pair_tau[used].min()) if len(used) else float(s.tau0)
    t_all = time.perf_counter() - s.t1
    if s.t_kin is None:
        s.t_kin = t_all
        s.c_kin = time.process_time() - s.c1
    objective: dict[str, Any] = {"candidates": candidate_table(s.found)}
    if not s.checked:
        why = _failure_reason(s)
        return _result(s, False, why, objective=objective, seeds=s.seeds_tried, t_kin=s.t_kin, margin=margin)
    return _success(s, objective, margin, t_all)


def _checked_options(
    teeth_per_pair, seed, mode, n_candidates, time_limit, grow, min_feature, tau, built=(0.0, 0.0, 0.0)
) -> KinematicOptions:
    """design_kinematic's options as a KinematicOptions; InputError naming the first bad one."""
    mode = api_args.choice(api_args.Mode, "--mode", mode).value
    teeth_per_pair = api_args.teeth_per_pair_value(teeth_per_pair)  # the one set of bounds (core.api_args)
    if not isinstance(n_candidates, (int, np.integer)) or n_candidates < 1:
        raise InputError(f"n_candidates must be a positive integer, got {n_candidates!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if not np.isfinite(min_feature) or min_feature < 0:
        raise InputError(f"min_feature must be a finite length >= 0 mm, got {min_feature!r}")
    corner, clearance, min_width = (float(x) for x in built)
    if not (np.isfinite(min_width) and min_width >= 0):
        raise InputError(f"min_tooth_width must be a finite length >= 0 mm, got {min_width!r}")
    if not (np.isfinite(clearance) and clearance >= 0):
        raise InputError(f"clearance must be a finite length >= 0 mm, got {clearance!r}")
    if not (np.isfinite(corner) and (corner == 0 or corner >= clearance / 2)):
        raise InputError(
            f"tooth_corner must be 0 or at least half the clearance ({clearance / 2:g} mm), got {corner!r}"
        )
    user_tau = None if tau is None else _user_tau(tau)
    return KinematicOptions(
        teeth_per_pair, seed, mode, n_candidates, time_limit, grow, min_feature, user_tau, corner, clearance, min_width
    )


def start_search(shape, directions, protect, sphere, opts: KinematicOptions, t0: float, c0: float) -> KinematicSearch:
    """The search context: directions checked, the shape probed, protected regions parsed, the
    reference sphere (given or chosen), its cone partition, tau0 (mm), the inputs record, and the
    DesignContext with its sampled signed distance.  t0 / c0: wall / CPU clock at the stage's start."""
    from core.model.cones import check_directions

    d = check_directions(_directions(directions))
    probe = ShapeProbe.from_any(shape)
    regions = prot.parse_regions(protect, probe.diagonal)
    center, radius = _sphere_override(sphere)
    if center is not None:
        ref = sphere_rule.reference_sphere(probe, center, radius)
    else:
        ref = _choose_centre(probe, regions, d)
    partition = cone_partition(d, ref.center)
    tau0 = max(TAU_FRACTION * probe.diagonal if opts.tau is None else opts.tau, float(opts.min_feature))
    inputs = {
        "directions": d.tolist(),
        "sphere": ref.to_dict(),
        "protect": [r.to_dict() for r in regions],
        "seed": int(opts.seed),
        "n_candidates": int(opts.n_candidates),
        "grow": bool(opts.grow),
        "shape": probe.to_dict(),
    }
    if opts.min_feature > 0:
        inputs["min_feature"] = float(opts.min_feature)
    if opts.tau is not None:
        inputs["tau"] = float(opts.tau)
    ctx = DesignContext(probe, partition, ref, tau0)  # arcs, ray exits: part of initialization
    ctx.min_half = 0.5 * opts.min_tooth_width
    ctx.tool_half = 0.5 * opts.min_feature if opts.min_tooth_width > 0 else 0.0
    ctx.built = (opts.tooth_corner, opts.clearance)
    ctx.sd_grid()  # sample the signed distance for the tooth growth now: part of initialization
    # ranks the grown candidates by the sliding share predicted for the built teeth
    predictor = HoldingPredictor(probe, tooth_corner=opts.tooth_corner, clearance=opts.clearance)
    graph = [[i, j] for i, j in partition.pairs]
    t_init, c_init = time.perf_counter() - t0, time.process_time() - c0
    return KinematicSearch(opts, ctx, regions, tau0, graph, inputs, t_init, c_init, predictor)


def _result(
    s: KinematicSearch,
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
    """The KinematicResult of a search (times in seconds; protected areas in mm^2)."""
    timings = {
        "init": s.t_init,
        "kinematic": t_kin,
        "candidates": max(t_all - t_kin, 0.0) if t_all else 0.0,
        "init_cpu": s.c_init,
        "kinematic_cpu": s.c_kin if s.c_kin is not None else 0.0,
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
        s.opts.mode,
        int(s.opts.teeth_per_pair),
        margin,
        s.graph,
        protected or {"areas": [], "total": 0.0, "crossing": False},
        s.inputs,
        thin or {},
    )


def _failure_reason(s: KinematicSearch) -> str:
    """Why the search found no valid design: rebuilt contacts failed, a pair fits no tooth, or none found."""
    empty = _unfit_pairs(s.ctx, s.found)
    why = "no valid design found"
    if s.failed_rebuilt:
        why += (
            f": {s.failed_rebuilt} candidate(s) passed the proxy rank test but failed Algorithm 1 on the "
            "rebuilt contacts"
        )
    elif empty:
        why += (
            f": no buildable tooth fits between parts {', '.join(f'{i + 1}-{j + 1}' for i, j in empty)} "
            "(their cone face is too thin inside the shape); try other directions, a different sphere "
            f"centre or a larger --teeth-per-pair{_size_hint(s)}"
        )
    else:
        why += f" with up to {s.opts.teeth_per_pair} teeth per pair over seeds {s.seeds_tried}; raise --teeth-per-pair or the seeds"
    return why


def _size_hint(s: KinematicSearch) -> str:
    """The other input that sets how small a tooth may be, when it does: cnc3's tool (teeth at least 2R + C)
    or the user's minimal thickness."""
    if s.opts.min_feature > 0 and s.opts.min_feature >= s.tau0:
        return f", or a smaller --tool-radius (cnc3 teeth are at least 2R + C = {s.opts.min_feature:.3g} mm wide)"
    if s.opts.tau is not None:
        return f", or a smaller --min-thickness (now {s.opts.tau:g} mm)"
    return ""


def _success(s: KinematicSearch, objective: dict[str, Any], margin: float | None, t_all: float) -> KinematicResult:
    """The result of a search that verified a candidate: the best one's protected-area record, its
    objective terms, the reason (with any margin relaxed or thin teeth taken) and the thin record."""
    ctx, tau0 = s.ctx, s.tau0
    best, model = s.checked[0]
    areas = prot.design_area(ctx, s.regions, best.batch) if s.regions else np.zeros(0)
    protected = {
        "areas": [float(a) for a in areas],
        "total": float(np.sum(areas)),
        "crossing": bool(np.sum(areas) > 0),
        "unit": "mm^2",
        "penalty": prot.penalty(areas, ctx.length),
    }
    objective.update(_best_objective(ctx, best))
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
    models = [m for _, m in s.checked]
    return _result(
        s,
        True,
        reason,
        model,
        models,
        s.reports[0],
        s.reports,
        objective,
        s.seeds_tried,
        s.t_kin,
        margin,
        protected,
        t_all,
        thin,
    )


def _best_objective(ctx: DesignContext, best: Candidate) -> dict[str, Any]:
    """The chosen candidate's objective terms, margins per pair (mm) and sliding area (mm^2)."""
    terms = {
        k: best.extra[k] for k in ("E", "rank_deficiency", "violation", "evaluations", "lp_failures") if k in best.extra
    }
    return {
        **terms,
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


def _unfit_pairs(ctx: DesignContext, found: list[Candidate]) -> list[tuple[int, int]]:
    """Pairs in which no buildable tooth was found (fast mode: empty pools; DE: no candidate used them)."""
    pools = ctx.pools
    if pools is not None:
        return [(f.i, f.j) for f in ctx.frames if pools[f.index] is None or len(pools[f.index]) == 0]
    if not found:
        return []
    used = set()
    for c in found:
        used.update(int(p) for p in c.batch.pair)
    return [(f.i, f.j) for f in ctx.frames if f.index not in used]


def verify_result_model(shape, model: InterfaceModel) -> dict[str, Any]:
    """Re-run the rebuilt-contact verification on a stored model (e.g. after from_dict)."""
    probe = ShapeProbe.from_any(shape)
    part = cone_partition(model.directions, model.sphere.center)
    ctx = DesignContext(probe, part, model.sphere, 0.0, n_arc_samples=3)  # margins are not re-imposed
    return verify_model(ctx, model)[2]
