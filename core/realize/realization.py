"""realize(shape, model) -> Realization: exact build123d parts from an InterfaceModel.

Stages (docs/design.md section 4.4, "Realization"), each recorded in Realization.checks and .timings:
 1. teeth   : tooth checks and repairs on the model (half-slab, thickness, spacing)   [teeth.py]
    thin_prescreen: the thin-material rule predicted on a mesh split of the input; a clear failure
              has the teeth beside it pulled back or dropped as the final rule would, and rejects the
              candidate before any B-rep boolean when that does not clear it     [thin_prescreen.py]
    thin_prediction: with clearance, the final rule predicted on the clearance regions' mesh split;
              a clear failure is repaired before the first build and the repaired model realized
              instead (docs/design.md 17.12)                                       [clearance_thin.py]
 2. nominal : primitives G_i (clearance 0), part_i = shape & G_i, tiling check.  The shape is cut
              once by the G_i's glued boundary faces (booleans.split_by_faces); a split that fails
              the volume / validity checks is retried as one general fuse, as Commons, fuzzy
              Commons, then with the centre (and every tooth) moved by a tiny offset      [primitives.py]
 3. fabrication: islands merged into the part they touch most; dihedral angles between cut faces
              (a tooth at a too-sharp edge is dropped and the model rebuilt; cone faces that meet
              too sharply reject the candidate)                                           [fabrication.py]
 4. clearance: primitives rebuilt with every mating plane moved back by c/2; gaps measured
 5. fillet  : outer cut edges rounded (r, r/2, edge by edge, time-limited)                [fillet.py]
 6. motion  : finite disassembly path sampled for collisions                              [motion_check.py]
 7. self-intersection: a tessellation screen, OCCT's exact test where it finds crossings  [tiling.py]
 8. thickness: the thin-material rule on the final parts; the teeth beside thin spots are pulled
              back or dropped and the model rebuilt, else the candidate is rejected (unless
              allow_thin)                                  [core/fabrication/thickness.py, thin_repair.py]
realize() runs these as step functions over one RealizeContext (core/realize/context.py): the split
and dihedral repair in split_steps.py, islands, clearance and rounds in part_steps.py, the checks in
check_steps.py.  It neither names nor colours the parts: name_parts() does, for callers that show them.
Lengths in model units (mm), times in seconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import build123d as bd
import numpy as np

from core.colours import part_colour
from core.errors import InputError
from core.fabrication.thickness import check_min_thickness, default_tau
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface
from core.realize.booleans import volume
from core.realize.check_steps import check_finite_motion, check_self_intersection, check_thickness, check_tiling
from core.realize.clearance_split import ClearanceAhead
from core.realize.clearance_thin import repair_predicted_thin
from core.realize.context import RealizationError, RealizeContext, RealizeOptions, tooth_near
from core.realize.part_steps import apply_clearance, apply_rounds, drop_gaps, merge_islands, record_gaps
from core.realize.split_steps import split_and_repair_dihedrals
from core.realize.teeth import repair_teeth
from core.realize.thin_prescreen import screen_candidate
from core.realize.thin_steps import retry_with_steps
from core.realize.wide_steps import retry_wider

__all__ = ["Realization", "RealizationError", "RealizeOptions", "name_parts", "name_solids", "realize"]

# every check a realization may record, in the order they run (checks["ran"] keeps this order)
CHECK_ORDER = (
    "teeth",
    "thin_prescreen",
    "thin_prediction",
    "split_attempts",
    "dihedral",
    "islands",
    "tiling",
    "clearance",
    "fillet",
    "milling",
    "finite_motion",
    "path_uniqueness",
    "self_intersection",
    "thickness",
)


@dataclass
class Realization:
    """Parts (final, with clearance and fillets), nominal parts (for contact judgement), checks, timings."""

    parts: list[bd.Solid]
    nominal_parts: list[bd.Solid]
    model: InterfaceModel  # the teeth actually built, after repairs
    checks: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    clearance: float = 0.0
    fillet: float = 0.0

    def compound(self, label: str = "assembly") -> bd.Compound:
        """The final parts as one labelled build123d Compound (names and colours survive STEP export)."""
        return bd.Compound(children=list(self.parts), label=label)

    def to_dict(self) -> dict:
        """JSON-able record: the model built (after repairs), every check, timings (s), volumes (mm^3)."""
        return {
            "clearance": self.clearance,
            "fillet": self.fillet,
            "model": self.model.to_dict(),
            "checks": self.checks,
            "timings": self.timings,
            "part_volumes": [float(p.volume) for p in self.parts],
            "nominal_part_volumes": [float(p.volume) for p in self.nominal_parts],
        }


def _as_solid(shape) -> bd.Solid:
    if isinstance(shape, bd.Solid):
        return shape
    if isinstance(shape, bd.Shape):
        s = shape.solids()
        if len(s) == 1:
            return s[0]
        raise InputError(f"the shape must be one solid, it has {len(s)}; fuse or pick one solid first")
    raise InputError(f"the shape must be a build123d Solid, got {type(shape).__name__}")


def _check_inputs(
    shape: bd.Solid,
    model: InterfaceModel,
    clearance: float,
    fillet: float,
    mill_radius: float,
    diag: float,
    shape_vol: float,
    input_checked: bool,
) -> None:
    for name, v in (("clearance", clearance), ("fillet", fillet), ("mill_radius", mill_radius)):
        if not np.isfinite(v) or v < 0:
            raise InputError(f"{name} must be a finite length >= 0 mm, got {v}")
    if shape_vol <= 0 or not (input_checked or shape.is_valid):
        raise InputError("the shape is not a valid closed solid (zero volume or BRepCheck failure); repair it first")
    c = np.asarray(model.sphere.center, dtype=float)
    lo, hi = (np.array(tuple(v)) for v in (shape.bounding_box().min, shape.bounding_box().max))
    if not (shape.is_inside(bd.Vector(*c)) or (np.all(c > lo) and np.all(c < hi))):  # inside, or in a hole
        raise InputError("the reference-sphere centre lies outside the shape; the model does not belong to it")
    if clearance >= 0.1 * diag:
        raise InputError(
            f"clearance {clearance} mm is too large for a shape of diagonal {diag:.4g} mm; use less than 10 % of it"
        )


def realize(
    shape,
    model: InterfaceModel,
    *,
    clearance: float = 0.0,
    fillet: float = 0.0,
    min_thickness: float | None = None,
    min_dihedral_deg: float = 18.0,
    motion_check: bool = True,
    fillet_time_limit: float = 20.0,
    fillet_budget: float = 40.0,
    max_retries: int = 4,
    max_repairs: int = 4,
    allow_thin: bool = False,
    thin_repairs: int = 2,
    path_check: bool = False,
    mill_radius: float = 0.0,
    self_check: bool = False,
    input_checked: bool = False,
    tooth_corner: float = 0.0,
    beside_rounds: Callable[[list[bd.Solid]], None] | None = None,
) -> Realization:
    """Exact parts that tile `shape` (mm) following `model`; see the module doc for the stages.

    min_thickness: tau, the thinnest material the cut may make (mm; default 2 % of the bbox diagonal).
    fillet_time_limit / fillet_budget: CPU seconds per fillet attempt / for the whole fillet stage.
    mill_radius: round concave edges between cut faces for a milling tool of this radius (mm), and
            their mating convex edges at mill_radius - clearance (core.realize.milling).
    self_check: run OCCT's exact self-interference test on every final part (by default it runs only
            on parts whose tessellation shows crossing triangles of new faces).
    path_check: also test that the motion stays the only one along the first part of the path
            (needs motion_check; runs contact detection twice on moved nominal parts).
    tooth_corner: nominal corner radius (mm) of every tooth footprint (rounded-rectangle teeth; the cnc3
            process, core.process.cnc3); the tooth keeps tooth_corner - c/2, its hole tooth_corner + c/2.
    input_checked: the caller has already validated `shape` (core.io.shape_input.load_shape does:
            BRepCheck, or a closed oriented manifold mesh), so BRepCheck is not run on it again
            (0.7 s on a 3k-face mesh solid).
    beside_rounds: the caller's work on the nominal parts, called once by the fillet stage when at most
            one of its attempts computes, so it uses a core the attempts leave idle (never without fillets;
            core.pipeline verifies the nominal parts there: docs/design.md 17.19).
    allow_thin: keep parts that break the thin-material rule (checks["thickness"] says where)
            instead of rejecting them (RealizationError) once thin_repairs rounds of tooth
            repairs have not fixed them.
    Raises InputError for bad arguments and RealizationError when no sound parts can be made.
    """
    opts = RealizeOptions(
        clearance=clearance,
        fillet=fillet,
        min_thickness=min_thickness,
        min_dihedral_deg=min_dihedral_deg,
        motion_check=motion_check,
        fillet_time_limit=fillet_time_limit,
        fillet_budget=fillet_budget,
        max_retries=max_retries,
        max_repairs=max_repairs,
        allow_thin=allow_thin,
        thin_repairs=thin_repairs,
        path_check=path_check,
        mill_radius=mill_radius,
        self_check=self_check,
        input_checked=input_checked,
        tooth_corner=tooth_corner,
        beside_rounds=beside_rounds,
    )
    return realize_steps(shape, model, opts)


def realize_steps(shape, model: InterfaceModel, opts: RealizeOptions) -> Realization:
    """realize() as its sequence of steps over one context (times in seconds, checks as recorded)."""
    t_all = time.perf_counter()
    ctx = start(shape, model, opts)
    repair_tooth_sizes(ctx)
    prescreen_thin(ctx)
    predicted = repair_predicted_thin(ctx, lambda m, o: realize_steps(ctx.shape, m, o))
    if predicted is not None:
        return predicted
    ahead = ClearanceAhead(ctx) if opts.clearance > 0 else None
    try:
        split_and_repair_dihedrals(ctx)
        merge_islands(ctx)
        check_tiling(ctx)
    except BaseException:
        if ahead is not None:
            ahead.cancel()
        raise
    try:
        apply_clearance(ctx, ahead)
        check_finite_motion(ctx)
        apply_rounds(ctx)
        check_self_intersection(ctx)
        again = check_thickness(ctx, lambda m, o: _rebuilt(ctx, m, o))
        if again is not None:
            return again
        record_gaps(ctx)
    finally:
        drop_gaps(ctx)  # a stage raised, or the thin rule rebuilt the parts: their gaps are not wanted
    ctx.checks["ran"] = [k for k in CHECK_ORDER if k in ctx.checks]
    ctx.timings["total"] = time.perf_counter() - t_all
    return Realization(ctx.parts, ctx.nominal_parts, ctx.model, ctx.checks, ctx.timings, opts.clearance, opts.fillet)


def _rebuilt(ctx: RealizeContext, model: InterfaceModel, opts: RealizeOptions) -> Realization:
    """The thin rule's rebuild, after the parts it replaces stopped measuring their gaps in the child
    (should the rebuild fail and those parts stand, with allow_thin, record_gaps measures them here)."""
    if ctx.gap_task is not None:
        ctx.gap_task.cancel()
    return realize_steps(ctx.shape, model, opts)


def start(shape, model: InterfaceModel, opts: RealizeOptions) -> RealizeContext:
    """The context of one realization: the inputs checked (InputError), the cone partition, tau, and
    the model with a PairInterface for every neighbouring pair (the model may omit pairs without
    teeth; every neighbouring pair still gets its cone face)."""
    shape = _as_solid(shape)
    bb = shape.bounding_box()
    diag = float(bb.diagonal)
    shape_vol = volume(shape)
    _check_inputs(shape, model, opts.clearance, opts.fillet, opts.mill_radius, diag, shape_vol, opts.input_checked)
    tau = default_tau(diag) if opts.min_thickness is None else check_min_thickness(opts.min_thickness, diag)
    part = cone_partition(model.directions, model.sphere.center)
    want = {(p.i, p.j) for p in model.pairs}
    if not want <= set(part.pairs):
        raise RealizationError(
            f"the model has interfaces between parts that are not neighbours: "
            f"{sorted((a + 1, b + 1) for a, b in want - set(part.pairs))}"
        )
    full_pairs = {(p.i, p.j): p for p in model.pairs}
    model = InterfaceModel(
        model.directions,
        model.sphere,
        [full_pairs.get((i, j)) or PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
        list(model.steps),
    )
    lo, hi = np.array(tuple(bb.min)), np.array(tuple(bb.max))
    return RealizeContext(shape, opts, model, part, lo, hi, diag, shape_vol, tau, opts.thin_repairs)


def repair_tooth_sizes(ctx: RealizeContext) -> None:
    """Stage teeth: tooth checks and repairs on the model (half-slab, thickness, spacing), and for
    rounded tooth corners (opts.tooth_corner, mm) that every tooth is wider than its corners."""
    t0 = time.perf_counter()
    clearance, corner = ctx.opts.clearance, ctx.opts.tooth_corner
    ctx.model, teeth_rep = repair_teeth(ctx.model, ctx.part, ctx.tau, clearance, slab_margin=ctx.slab_margin)
    ctx.checks["teeth"] = teeth_rep.to_dict()
    if corner > 0:
        if corner < clearance / 2:
            raise InputError(f"tooth corner radius {corner} mm is below half the clearance {clearance} mm")
        narrow = [
            (p.i + 1, p.j + 1, 2 * min(t.half_u, t.half_v))
            for p in ctx.model.pairs
            for t in p.teeth
            if min(t.half_u, t.half_v) <= corner * (1 + 1e-9)
        ]
        if narrow:
            i, j, width = narrow[0]
            raise RealizationError(
                f"a tooth of pair {i}-{j} is {width:.4g} mm wide, too narrow for corners of radius "
                f"{corner:.4g} mm (it must be wider than {2 * corner:.4g} mm)"
            )
    ctx.timings["teeth"] = time.perf_counter() - t0


def prescreen_thin(ctx: RealizeContext) -> None:
    """Stage thin pre-screen: the thin-material rule predicted on a mesh split, so a doomed candidate
    costs no B-rep boolean (RealizationError); the teeth it moved are in ctx.model.  Its repair
    rounds (mesh splits, no B-rep) are not taken from ctx.thin_repairs, the budget of B-rep rebuilds:
    with allow_thin it does not run, and the final rule must get the same rounds either way."""
    t0 = time.perf_counter()
    tau = ctx.tau

    def screen(model: InterfaceModel) -> tuple:
        return screen_candidate(
            ctx.shape,
            model,
            ctx.part,
            tau,
            allow_thin=ctx.opts.allow_thin,
            thin_repairs=ctx.thin_repairs,
            tooth_near=lambda m: lambda p: tooth_near(m, p, 2 * tau),
        )

    verdict = retry_with_steps(ctx.shape, ctx.model, ctx.part, tau, screen, screen(ctx.model))
    verdict = retry_wider(ctx.shape, ctx.model, ctx.part, tau, screen, verdict)
    ctx.checks["thin_prescreen"], ctx.model, doomed, _rounds = verdict
    ctx.timings["thin_prescreen"] = time.perf_counter() - t0
    if doomed:
        raise RealizationError(doomed)


def name_parts(real: Realization) -> Realization:
    """Name the final and nominal parts "part 1" .. "part K" and give them the palette's colours
    (core.colours), in place, for callers that verify, show or write them; returns `real`."""
    for solids in (real.parts, real.nominal_parts):
        name_solids(solids)
    return real


def name_solids(solids: list[bd.Solid]) -> None:
    """One list of parts named "part 1" .. "part K" with the palette's colours, in place (name_parts)."""
    for i, p in enumerate(solids):
        p.label = f"part {i + 1}"
        p.color = bd.Color(*part_colour(i))
