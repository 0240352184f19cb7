"""The whole design pipeline: shape + directions -> verified, exported B-rep parts.

    load shape (core.io.shape_input) -> kinematic design (core.kinematic_design.kinematic) -> for each ranked candidate:
    realize (core.realize) -> verify the FINAL geometry (core.verify, Algorithm 1) -> first one that passes.

A design is reported valid only when the realized parts pass the unique-coordinate-motion test with the
requested directions; otherwise the next kinematic candidate is tried, and when none passes the result says
why for each candidate.  With a clearance the final parts are verified with `gap=clearance` (mating faces
are that far apart) and the nominal parts (no clearance) are verified too and recorded.

`stage="kinematic"` stops after the kinematic stage (no B-rep parts): the record then holds the contact
model and its verification on the model's own contacts.

Export builds the whole folder in a staging folder and swaps it in at once (core.io.outdir), so a failure
or an interruption never leaves a partial or mixed design behind.
"""

from __future__ import annotations

import functools
import os
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, NamedTuple, Sequence

import numpy as np

from core import api_args
from core.api_args import DesignOptions, Mode, Stage
from core.errors import InputError
from core.kinematic_design.thin_aware import thin_aware_centre
from core.limits import check_part_count
from core.nominal_ahead import NominalAhead
from core.process.options import Process, check_tool_fits_shape
from core.process.wall_contact import contacts_wide, wide_models

if TYPE_CHECKING:  # the stage modules load OCCT: imported where used, so `import core` stays fast
    import build123d as bd

    from core.io.mesh_parts import MeshParts
    from core.io.shape_input import LoadedShape
    from core.kinematic_design.kinematic import KinematicResult
    from core.kinematics.motion import MotionReport
    from core.model.interface import InterfaceModel
    from core.process.cnc3 import Machining
    from core.realize import Realization
    from core.side_process import SideTask

SEED_STRIDE = 1000  # seed offset of a kinematic rerun (the fast search itself uses seed, seed+1, seed+2)


class DesignFailed(RuntimeError):
    """No candidate gave a valid design; `.result` holds the failed DesignResult (reasons in .record)."""

    def __init__(self, message: str, result: "DesignResult"):
        super().__init__(message)
        self.result = result


@dataclass
class DesignResult:
    """What `design` produced.

    parts:      labelled, coloured build123d Solids in part order (empty for stage "kinematic" or failure).
    directions: (K, 3) directions in part order (as given; magnitudes kept).
    valid:      True only if the final geometry passed Algorithm 1 with the requested directions.
    reason:     one line: what was found, or why no candidate was valid.
    report:     the MotionReport of the final geometry (None if nothing was realized; stage "kinematic":
                the model's own verification is record["verification"]).
    record:     the design.json dict (inputs, directions, sphere, contact graph, interfaces, timings,
                verification, versions).
    kinematic, realization, shape, shape_info: the stage results, for scripts that want more.
    """

    parts: list[bd.Solid]
    directions: np.ndarray
    valid: bool
    reason: str
    report: MotionReport | None
    record: dict[str, Any]
    stage: Stage = Stage.FULL
    kinematic: KinematicResult | None = None
    realization: Realization | None = None
    shape: bd.Solid | None = None
    shape_info: dict[str, Any] = field(default_factory=dict)
    machining: Machining | None = None  # cnc3 designs: setups, cut areas, the checker's verdict
    mesh_parts: MeshParts | None = None  # a mesh input's parts at full resolution

    @property
    def labels(self) -> list[str]:
        return [p.label for p in self.parts]

    def compound(self):
        """A build123d Compound whose children are the parts (names and colours kept in STEP)."""
        from core.io.export import assembly_compound

        return assembly_compound(self.parts)

    def cq_assembly(self):
        """A CadQuery Assembly with one named, coloured child per part."""
        import cadquery as cq

        assy = cq.Assembly(name="coordasm_assembly")
        for p in self.parts:
            c = p.color
            rgba = tuple(c) if c is not None else (0.7, 0.7, 0.7, 1.0)
            assy.add(cq.Solid(p.wrapped), name=p.label, color=cq.Color(*rgba[:4]))
        return assy

    def summary(self) -> dict[str, Any]:
        """The `design --json` summary: valid, reason, verification report, timings."""
        from core.design_notes import design_warnings, fillet_outcome

        return {
            "valid": self.valid,
            "reason": self.reason,
            "stage": self.stage,
            "n_parts": int(len(self.directions)),
            "held": self.record["held"],
            "directions_source": self.record.get("inputs", {}).get("directions_source"),
            **({"members": self.record["members"]} if "members" in self.record else {}),
            "fillet": fillet_outcome(self.record),
            "warnings": design_warnings(self.record),
            "verification": self.record.get("verification"),
            "stability": design_section_summary(self.record.get("stability")),
            "thin_material": self.record.get("thin_material"),
            "holding": self.record.get("holding"),
            "timings": self.record.get("timings"),
            "mesh_outputs": self.record.get("mesh_outputs"),
            **({"machining": self.machining.summary()} if self.machining is not None else {}),
        }

    def export(
        self, out_dir: str | os.PathLike, formats: Iterable[str] = ("step",), explode: float | None = None, plan=None
    ) -> dict[str, Any]:
        """Write the design into out_dir (created): assembly.step (stage full), design.json, and the extra
        formats (iges, stl, 3mf) and exploded STEP (explode mm along the directions).  Returns what was
        written ({kind: path or [paths]}).  Refuses an invalid design.  The folder is built whole and swapped
        in at once, replacing an earlier design (core.io.outdir; plan: its check_out_dir result, made here
        when None)."""
        from core.io.export import check_explode, export_assembly, write_json
        from core.io.outdir import check_out_dir, write_out_dir

        if not self.valid:
            raise DesignFailed(f"not exporting an invalid design: {self.reason}", self)
        plan = plan if plan is not None else check_out_dir(out_dir)
        if explode is not None and self.stage == "full":
            check_explode(explode, self.parts)
        kinds: dict[str, Any] = {}

        def build(tmp: Path) -> list[str]:
            if self.stage == "full":
                kinds.update(
                    export_assembly(
                        self.parts,
                        tmp,
                        formats=formats,
                        directions=self.directions,
                        explode=explode,
                        record=None,
                        meshes=self.mesh_parts,
                    )
                )
                if self.machining is not None:  # per part a STEP in its first setup's frame, for CAM
                    from core.process.cnc3 import write_cnc_steps

                    kinds["cnc_step"] = write_cnc_steps(
                        self.parts, [p["machining"] for p in self.record["parts"]], tmp / "cnc"
                    )
            self.record["written"] = sorted(_relative(kinds, tmp))
            kinds["design_json"] = str(write_json(self.record, tmp / "design.json"))
            for kind, value in kinds.items():  # paths inside the folder, so they hold after the swap
                kinds[kind] = (
                    [str(Path(p).relative_to(tmp)) for p in value]
                    if isinstance(value, list)
                    else str(Path(value).relative_to(tmp))
                )
            return self.record["written"]

        write_out_dir(plan, build)
        out = plan.path
        return {
            kind: [str(out / p) for p in value] if isinstance(value, list) else str(out / value)
            for kind, value in kinds.items()
        }


def design_section_summary(section: dict[str, Any] | None) -> dict[str, Any] | None:
    from core.physics.design_section import summary

    return None if section is None else summary(section)


def _relative(written: dict[str, Any], root: Path) -> list[str]:
    names = []
    for value in written.values():
        for p in value if isinstance(value, list) else [value]:
            names.append(str(Path(p).relative_to(root)))
    return names + ["design.json"]


# ------------------------------------------------------------------------------------------ directions


def resolve_directions(
    directions=None, preset: str | None = None, parts: int | None = None, shape=None
) -> tuple[np.ndarray, dict]:
    """Exactly one of explicit directions, a preset name, or a part count -> ((K, 3) array, source info).
    A built-in shape with directions of its own (a beam node: every beam out along its axis) needs none."""
    from core.model.cones import check_directions

    given = [x is not None for x in (directions, preset, parts)]
    if not any(given) and (own := own_directions(shape)) is not None:
        return check_directions(api_args.directions(own)), {"kind": "builtin", "shape": shape}
    if sum(given) != 1:
        raise InputError(
            "give exactly one of: directions (--directions FILE), a preset (--preset NAME) or a part count (--parts K)"
        )
    if directions is not None:
        d = api_args.directions(directions)
        source: dict[str, Any] = {"kind": "explicit"}
    else:
        from core.kinematic_design.presets import preset_directions

        if preset is not None:
            d = preset_directions(preset)
            source = {"kind": "preset", "preset": preset}
        else:
            if isinstance(parts, bool) or not isinstance(parts, (int, np.integer)):
                raise InputError(f"--parts must be a whole number of parts, got {parts!r}")
            check_part_count(int(parts))
            d = preset_directions(int(parts))
            source = {"kind": "parts", "parts": int(parts)}
    check_part_count(len(d))
    return check_directions(d), source


def own_directions(shape) -> list[tuple[float, float, float]] | None:
    """The directions a built-in shape named `shape` comes with (core.shapes.BUILTIN_DIRECTIONS), else None."""
    if not isinstance(shape, str):
        return None
    from core.shapes import BUILTIN_DIRECTIONS

    own = BUILTIN_DIRECTIONS.get(shape)
    return None if own is None else list(own)


# ------------------------------------------------------------------------------------ run state


class ValidCandidate(NamedTuple):
    """A candidate whose final parts passed: its rank in its search, the model, the parts and verdicts."""

    rank: int
    model: InterfaceModel
    real: Realization
    report: MotionReport
    nominal: MotionReport | None
    reason: str


@dataclass
class DesignInput:
    """The checked inputs of one run: directions (K, 3), part styles, the loaded shape and tau (mm)."""

    directions: np.ndarray
    source: dict[str, Any]  # how the directions were given (record "directions_source")
    part_names: list[str] | None
    part_colors: list | None
    loaded: LoadedShape
    min_thickness: float | None
    sphere: Any = None  # the reference sphere every search uses (kinematic_step: thin_aware_centre's)

    @functools.cached_property
    def probe(self) -> Any:
        """The ShapeProbe of what the kinematic stage probes: a mesh input's triangles (the solid has exactly
        these; skips re-tessellating thousands of B-rep faces: bunny init 3.4 s -> 0.6 s, same result), else
        the solid.  Built once: the thin-aware centre search and every kinematic search share it."""
        from core.model.shape_probe import ShapeProbe

        return ShapeProbe.from_any(self.loaded.triangles or self.loaded.solid)


@dataclass
class DesignRun:
    """One run's state, handed from step to step of `design` (times in s from t0)."""

    opts: DesignOptions
    inp: DesignInput
    t0: float
    timings: dict[str, float]
    record: dict[str, Any]
    kin: KinematicResult
    models: list[InterfaceModel]
    tried: list[dict[str, Any]] = field(default_factory=list)
    valid: list[ValidCandidate] = field(default_factory=list)
    mach_of: dict[int, Machining | None] = field(default_factory=dict)  # cnc3: per valid realization (id)
    hold_of: dict[int, dict[str, Any]] = field(default_factory=dict)  # holding section per valid realization
    stability_of: dict[int, SideTask] = field(default_factory=dict)  # its stability section, computing beside
    stop: bool = False  # a failure that no other candidate of these directions can avoid (cnc3 setups)
    t_real: float = 0.0
    t_ver: float = 0.0

    def common(self) -> dict[str, Any]:
        """The DesignResult fields every outcome shares."""
        return dict(
            directions=self.inp.directions,
            record=self.record,
            kinematic=self.kin,
            shape=self.inp.loaded.solid,
            shape_info=self.inp.loaded.info,
            stage=self.opts.stage,
        )


# ------------------------------------------------------------------------------------------ helpers


def _candidate_models(kin: KinematicResult) -> list[InterfaceModel]:
    """The ranked candidate interface models of a KinematicResult (best first)."""
    models = list(kin.candidates)
    if kin.model is not None and not any(m is kin.model for m in models):
        models.insert(0, kin.model)
    return models


def _accept(
    final: MotionReport, nominal: MotionReport | None, real: Realization, rounds: bool = False
) -> tuple[bool, str]:
    """Is a realized candidate a valid design?  (verdict, one-line reason)

    * The final parts (clearance and fillets included) must pass Algorithm 1 with the requested directions,
      contacts found within `gap = clearance`.  One exception: with both a clearance and fillets, the
      fillets of neighbouring parts lie within the gap along every rounded cut edge, and the verifier cannot
      analyse curved contacts; then the verdict on the planar contacts is used, and only if the nominal
      parts pass as well.
    * With a clearance the nominal parts (no clearance, no fillets) must pass too: contacts are judged on
      the nominal geometry (docs/design.md section 4.4, "Realization").
    * The realization's finite-motion check (parts never collide along the path), when it ran, must pass.
    * Rounds (cnc3's rounded teeth, or fillets with a clearance) are verified on the planar contacts
      (`_skip_curved`): a tooth round and its pocket's are offsets of each other, C apart (touching at
      C = 0), and fillets lie within the gap; extra contacts can only remove motions, and the finite-motion
      check below shows they do not block the target one.
    """
    ok = bool(final.unique_coordinate_motion)
    reason = final.reason
    if ok and final.curved_analysed is False:
        reason += (
            f" (on the planar contacts; the curved {'tooth rounds' if rounds else 'fillet faces'} "
            "within the clearance gap are not contacts)"
        )
    if ok and nominal is not None and not nominal.unique_coordinate_motion:
        return False, f"nominal parts: {nominal.reason}"
    motion = real.checks.get("finite_motion")
    if ok and isinstance(motion, dict) and motion.get("ok") is False:
        return False, f"parts collide along the disassembly path: {motion.get('collisions')}"
    return ok, reason


def _skip_curved(clearance: float, fillet: float, process: Process) -> bool:
    """Do the final parts' curved faces come only from rounds the design made (see _accept)?"""
    return process.cnc3 or (clearance > 0 and fillet > 0)


def _contact_graph(kin: KinematicResult, model: InterfaceModel | None) -> list[list[int]]:
    """Neighbouring part pairs (0-based): the kinematic stage's graph, else the model's pairs."""
    if kin.contact_graph:
        return [[int(a), int(b)] for a, b in kin.contact_graph]
    return [] if model is None else [[p.i, p.j] for p in model.pairs]


def _part_styles(labels, colors, k: int) -> tuple[list[str] | None, list | None]:
    """Checked part labels and colours (None entries take the palette colour), or None for the defaults."""
    from core.colours import part_colour

    for name, vals in (("labels", labels), ("colors", colors)):
        if vals is not None and len(vals) != k:
            raise InputError(f"{len(vals)} {name} for {k} parts; give one per part")
    names = [str(v) for v in labels] if labels is not None else None
    rgb = None
    if colors is not None:
        rgb = [tuple(float(c) for c in v)[:3] if v is not None else part_colour(i) for i, v in enumerate(colors)]
        if any(len(c) != 3 or not all(0.0 <= x <= 1.0 for x in c) for c in rgb):
            raise InputError("part colors must be RGB triples with components in 0..1")
    return names, rgb


# ------------------------------------------------------------------------------------------- pipeline

OPTION_NAMES = ("directions", "preset", "parts", "labels", "colors", "tool_radius", "max_setups") + tuple(
    f.name for f in fields(DesignOptions)
)


def design(
    shape: Any,
    directions: Any = None,
    *,
    preset: str | None = None,
    parts: int | None = None,
    teeth_per_pair: int | None = None,
    seed: int = 0,
    clearance: float = 0.0,
    fillet: float = 0.0,
    protect: Any = None,
    units: str = "mm",
    stage: Stage | str = Stage.FULL,
    mesh_faces: int | None = 5000,
    allow_self_intersection: bool = False,
    max_candidates: int | None = None,
    kinematic_retries: int = 1,
    mode: Mode | str = Mode.FAST,
    process: str = "default",
    tool_radius: float | None = None,
    max_setups: int | None = None,
    labels: Sequence[str] | None = None,
    colors: Sequence[Any] | None = None,
    sphere: Any = None,
    up: Any = None,
    friction: float = 0.4,
    rank_stability: bool = False,
    min_thickness: float | None = None,
    allow_thin: bool = False,
    max_faces: int | None = None,
    **unknown: Any,
) -> DesignResult:
    """Design a coordinate-motion assembly of `shape`.

    shape:      file path (STEP/BREP/STL/OBJ/PLY), built-in name (sphere, torus, bowl, ...) or a solid.
    directions: (K, 3) disassembly directions in part order; or `preset` (planar3, tetra4, octa6, sphereN)
                or `parts` (K evenly spread directions).  Exactly one of the three.
    teeth_per_pair: most teeth per neighbouring pair the kinematic search may use (paper M; default 3;
                bounds in core.api_args).  max_faces: its deprecated old name (DeprecationWarning).
    seed:       random seed of the kinematic search (same seed, same result).
    clearance:  mm of play between mating faces (each face moved back by clearance/2).
    fillet:     mm radius for the edges where rounding keeps the motion (skipped edges are reported).
    protect:    protected regions for the kinematic stage (passed through).
    units:      unit of mesh/BREP files (mm, cm, m, in).  mesh_faces: decimation target for meshes (triangles).
    stage:      Stage.FULL / "full" (B-rep parts) or Stage.KINEMATIC / "kinematic" (contact model only).
    mode:       kinematic search: Mode.FAST / "fast" (default) or Mode.DE / "de" (differential evolution).
    max_candidates: try at most this many ranked candidates per kinematic search (None: all);
    kinematic_retries: when every candidate fails on the real geometry, search again this many times with
                the seed moved by SEED_STRIDE.
    process:    "default", or "cnc3": every part cut alone by a flat end mill of radius `tool_radius` (mm)
                in at most `max_setups` (default 3) setups; teeth sized and rounded for it by construction,
                the final parts checked by core.fabrication.cnc3 (core.process.cnc3).
    sphere:     reference-sphere centre override for the kinematic stage (mm; None: the stage's rule).
    labels, colors: optional names and RGB colours (0..1; None entries: palette) of the parts, in part order
                (joints from members pass theirs: core.joints.design_members).
    up, friction: the design's upward direction (default +Z) and Coulomb mu for its "stability" section
                (core.physics.design_section); rank_stability: build up to RANK_CANDIDATES valid candidates
                and keep the one that holds with the least mu*.
    min_thickness: tau (mm), the thinnest material the cut may make (default 2 % of the bbox diagonal);
    allow_thin: accept a candidate that breaks the thin-material rule (core.fabrication.thickness); the
                record's "thin_material" then says where the thin material is.
    Returns a DesignResult; raises InputError on bad input (an unknown option too) and DesignFailed when
    no candidate is valid.
    """
    # stage modules are imported before the clock starts: the timings measure work, not imports
    import build123d  # noqa: F401

    import core.kinematic_design.kinematic  # noqa: F401
    import core.realize  # noqa: F401
    import core.verifier  # noqa: F401

    t0 = time.perf_counter()
    api_args.unknown_options(unknown, OPTION_NAMES)
    opts = api_args.design_options(
        teeth_per_pair=api_args.teeth_alias(teeth_per_pair, max_faces),
        seed=seed,
        clearance=clearance,
        fillet=fillet,
        protect=protect,
        units=units,
        stage=stage,
        mesh_faces=mesh_faces,
        allow_self_intersection=allow_self_intersection,
        max_candidates=max_candidates,
        kinematic_retries=kinematic_retries,
        mode=mode,
        process=process,
        tool_radius=tool_radius,
        max_setups=max_setups,
        sphere=sphere,
        up=up,
        friction=friction,
        rank_stability=rank_stability,
        min_thickness=min_thickness,
        allow_thin=allow_thin,
    )
    return design_with(shape, opts, directions, preset=preset, parts=parts, labels=labels, colors=colors, t0=t0)


def design_with(
    shape: Any,
    opts: DesignOptions,
    directions: Any = None,
    *,
    preset: str | None = None,
    parts: int | None = None,
    labels: Sequence[str] | None = None,
    colors: Sequence[Any] | None = None,
    t0: float | None = None,
) -> DesignResult:
    """`design` with options already checked (api_args.design_options): the steps in order."""
    t0 = time.perf_counter() if t0 is None else t0
    inp = load_step(shape, opts, directions, preset, parts, labels, colors)
    run = kinematic_step(shape, opts, inp, t0)
    if opts.stage is Stage.KINEMATIC:
        return kinematic_only(run)
    realize_candidates(run)
    if not run.valid:
        raise failed(run)
    return record_step(run)


def load_step(shape, opts: DesignOptions, directions, preset, parts, labels, colors) -> DesignInput:
    """Step 1: directions, part styles and the loaded shape (tau checked before the search, not after)."""
    from core.io.shape_input import load_shape

    d, dir_source = resolve_directions(directions, preset, parts, shape)
    part_names, part_colors = _part_styles(labels, colors, len(d))
    loaded = load_shape(
        shape, units=opts.units, mesh_faces=opts.mesh_faces, allow_self_intersection=opts.allow_self_intersection
    )
    diagonal = loaded.solid.bounding_box(optimal=False).diagonal
    check_tool_fits_shape(opts.process, diagonal)
    tau = opts.min_thickness
    if tau is not None:
        from core.fabrication.thickness import check_min_thickness

        tau = check_min_thickness(tau, diagonal)
    return DesignInput(d, dir_source, part_names, part_colors, loaded, tau)


def search(inp: DesignInput, opts: DesignOptions, seed: int) -> KinematicResult:
    """One kinematic search of the run's shape and directions with this seed."""
    from core.kinematic_design.kinematic import design_kinematic

    return design_kinematic(
        inp.probe,
        inp.directions,
        teeth_per_pair=opts.teeth_per_pair,
        seed=seed,
        protect=opts.protect,
        mode=opts.mode.value,
        min_feature=opts.process.min_feature,
        tau=inp.min_thickness,
        sphere=inp.sphere,
        tooth_corner=opts.process.tooth_corner,
        clearance=opts.clearance,
        min_tooth_width=opts.process.min_wall_tooth_width,
    )


def kinematic_step(shape, opts: DesignOptions, inp: DesignInput, t0: float) -> DesignRun:
    """Step 2: the kinematic search, its timings and the record's inputs and contact model."""
    from core.model.cones import held_parts
    from core.versions import versions

    t_load = time.perf_counter()
    # cone faces grazing the surface leave thin material no tooth repairs: move the centre first
    inp.sphere, centre_search = thin_aware_centre(
        inp.loaded.solid, inp.probe, inp.directions, inp.min_thickness, sphere=opts.sphere, protect=opts.protect
    )
    kin = search(inp, opts, opts.seed)
    t_kin = time.perf_counter()
    init = float(kin.timings.get("init", 0.0))
    timings = {
        "load": t_load - t0,
        "init": init,
        "kinematic": float(kin.timings.get("kinematic", (t_kin - t_load) - init)),
    }
    timings["init"] += (centre_search or {}).get("seconds", 0.0)  # choosing the centre is initialisation
    models = wide_models(_candidate_models(kin), inp.probe, opts.process)
    best = models[0] if models else None
    record: dict[str, Any] = {
        "format": "coordasm-design/1",
        "inputs": _inputs_record(shape, opts, inp),
        "directions": inp.directions.tolist(),
        "held": held_parts(inp.directions),  # per part: zero direction, the part stays put
        "sphere": None if best is None else best.sphere.to_dict(),
        "contact_graph": _contact_graph(kin, best),
        "interface": None if best is None else best.to_dict(),
        "kinematic": kin.to_dict(),
        "versions": versions(),
    }
    record["centre_search"] = centre_search  # None: the user gave the centre or protected regions
    return DesignRun(opts, inp, t0, timings, record, kin, models)


def _inputs_record(shape, opts: DesignOptions, inp: DesignInput) -> dict[str, Any]:
    """design.json "inputs": what was asked, as checked."""
    inputs = {
        "shape": str(shape) if isinstance(shape, (str, os.PathLike)) else f"<{type(shape).__name__}>",
        "shape_info": inp.loaded.info,
        "directions_source": inp.source,
        "teeth_per_pair": opts.teeth_per_pair,
        "seed": opts.seed,
        "clearance": opts.clearance,
        "fillet": opts.fillet,
        "protect": opts.protect,
        "units": opts.units,
        "stage": opts.stage.value,
        "mesh_faces": opts.mesh_faces,
        "mode": opts.mode.value,
        "min_thickness": inp.min_thickness,
        "allow_thin": opts.allow_thin,
    }
    if opts.process.cnc3:
        inputs["process"] = opts.process.to_dict()
    return inputs


def kinematic_only(run: DesignRun) -> DesignResult:
    """stage "kinematic": the contact model and its verification on the model's own contacts."""
    kin = run.kin
    reason = kin.reason or ("kinematic model found" if kin.valid else "no valid contact model")
    run.timings["total"] = time.perf_counter() - run.t0
    run.record.update(timings=run.timings, valid=kin.valid, reason=reason, verification=kin.report)
    result = DesignResult(parts=[], valid=kin.valid, reason=reason, report=None, **run.common())
    if not kin.valid:
        raise DesignFailed(f"kinematic stage found no valid contact model: {reason}", result)
    return result


def realize_candidates(run: DesignRun) -> None:
    """Step 3: realize and verify the ranked candidates; when all of a search fail, search again with the
    seed moved by SEED_STRIDE (kinematic_retries times).  Fills run.valid, run.tried and the timings."""
    from core.fabrication.holding import holding_key

    opts, rounds, run_seed = run.opts, 0, run.opts.seed
    while True:
        limit = len(run.models) if opts.max_candidates is None else min(len(run.models), opts.max_candidates)
        for rank, model in enumerate(run.models[:limit]):
            if try_candidate(run, run_seed, rank, model) or run.stop:
                break  # enough valid ones, or (stop) no other candidate can do better
        if run.valid or run.stop or rounds >= opts.kinematic_retries or not run.models:
            break
        # every candidate of this search failed on the real geometry: search again with other seeds
        rounds += 1
        run_seed = opts.seed + SEED_STRIDE * rounds
        tk = time.perf_counter()
        run.kin = search(run.inp, opts, run_seed)
        run.timings["kinematic"] += time.perf_counter() - tk
        run.models = wide_models(_candidate_models(run.kin), run.inp.probe, opts.process)
        run.record["kinematic_reruns"] = run.record.get("kinematic_reruns", []) + [run.kin.to_dict()]
    if run.valid:
        # the face-holding one first (sliding share, then tooth section); stability ranking, when
        # asked, decides among them and keeps this order on ties (docs/design.md section 15)
        run.valid.sort(key=lambda v: holding_key(run.hold_of[id(v.real)]))
    run.timings.update(realize=run.t_real, verify=run.t_ver, total=time.perf_counter() - run.t0)
    run.record.update(timings=run.timings, candidates_tried=run.tried)


def try_candidate(run: DesignRun, run_seed: int, rank: int, model: InterfaceModel) -> bool:
    """Realize one candidate and verify its final parts; True when enough valid candidates are found."""
    from core.fabrication.holding import HOLD_CANDIDATES
    from core.physics import design_section
    from core.realize import RealizationError, name_parts, realize

    opts = run.opts
    proc = opts.process
    ta = time.perf_counter()
    label = {"seed": run_seed, "rank": rank}
    # with a clearance the nominal parts are verified too: in the fillet stage's idle core when it has one
    ahead = NominalAhead(run.inp.directions, not proc.cnc3) if opts.clearance > 0 and opts.fillet > 0 else None
    try:
        real = realize(
            run.inp.loaded.solid,
            model,
            clearance=opts.clearance,
            fillet=opts.fillet,
            input_checked=True,
            tooth_corner=proc.tooth_corner,
            min_thickness=run.inp.min_thickness,
            allow_thin=opts.allow_thin,
            beside_rounds=ahead,
        )
    except RealizationError as exc:
        run.t_real += time.perf_counter() - ta
        run.tried.append({**label, "result": "realization failed", "reason": str(exc)})
        return False
    name_parts(real)  # "part 1" .. and palette colours: the verification reports name them
    tb = time.perf_counter()
    run.t_real += tb - ta
    side = _start_stability(run, real)
    try:
        ok = _checked(run, label, rank, model, real, ahead)
    finally:
        run.t_ver += time.perf_counter() - tb
        if side is not None and run.valid and run.valid[-1].real is real:
            run.stability_of[id(real)] = side
        elif side is not None:
            side.cancel()  # rejected (or the checks raised): its stability is not wanted
    if not ok:
        return False
    wanted = design_section.RANK_CANDIDATES if opts.rank_stability else 1
    return len(run.valid) >= max(wanted, HOLD_CANDIDATES)


def _checked(
    run: DesignRun,
    label: dict[str, int],
    rank: int,
    model: InterfaceModel,
    real: Realization,
    ahead: NominalAhead | None,
) -> bool:
    """Verify a realized candidate's final (and nominal) parts, and in cnc3 that it can be cut; its entry in
    run.tried, and when it is valid in run.valid with its machining and holding sections."""
    from core.fabrication.holding import holding_section

    opts, d, proc = run.opts, run.inp.directions, run.opts.process
    report, nominal = verify_candidate(real, d, opts, proc, ahead)
    ok, why = _accept(report, nominal, real, rounds=proc.cnc3)
    entry = {**label, "result": "valid" if ok else "verification failed", "reason": why}
    if nominal is not None:
        entry["nominal_reason"] = nominal.reason
    mach = None
    if ok and proc.cnc3:
        from core.process.cnc3 import machine

        mach = machine(real, run.inp.loaded.solid, proc, float(run.inp.loaded.info["volume"]))
        if not mach.ok:
            ok, run.stop = False, mach.stop
            entry.update(result="not cuttable", reason=mach.reason)
    hold = holding_section(report) if ok else {}
    if ok and not contacts_wide(hold, proc):
        ok = False
        entry.update(result="narrow contact", reason=f"a contact region {hold['min_section_width']:.3g} mm wide < 2R")
    run.tried.append(entry)
    if not ok:
        return False
    run.valid.append(ValidCandidate(rank, model, real, report, nominal, why))
    run.mach_of[id(real)] = mach
    run.hold_of[id(real)] = hold
    entry["sliding_share"] = hold["sliding_share"]
    return True


def _start_stability(run: DesignRun, real: Realization) -> SideTask | None:
    """The stability section of a candidate that may be kept, computed in a side process beside its
    verifications (design_section.planar_section; docs/design.md 17.19), or None where the parent computes
    it as before: when it does not pay (_stability_beside), and for mesh inputs (their mesh outputs
    tessellate the final parts after the stability stage, which drops the parts' meshes)."""
    from core.physics import design_section
    from core.side_process import SideTask

    opts = run.opts
    if not _stability_beside(opts) or run.inp.loaded.full_triangles is not None:
        return None
    d, parts = run.inp.directions, list(real.parts)
    return SideTask(design_section.planar_section, parts, d, opts.up, opts.friction, opts.clearance)


def _stability_beside(opts: DesignOptions) -> bool:
    """Is the stability worth a side process?  On rounded parts it costs ~0.6-0.9 s CPU (their blend
    surfaces' boxes and floor clouds), more than the fork and the pages both processes then copy; on
    plain parts (~0.2 s) it did not pay on a busy machine (docs/design.md 17.19).  With stability ranking
    every valid candidate is scored in the parent."""
    return opts.fillet > 0 and not opts.rank_stability


def verify_candidate(
    real: Realization, d: np.ndarray, opts: DesignOptions, proc: Process, ahead: NominalAhead | None = None
) -> tuple[MotionReport, MotionReport | None]:
    """Algorithm 1 on the final parts (within the clearance gap) and, with a clearance, on the nominal ones
    (ahead: their report when the fillet stage made it, docs/design.md 17.19)."""
    from core.verifier import verify

    skip = _skip_curved(opts.clearance, opts.fillet, proc)
    report = verify(list(real.parts), directions=d, gap=opts.clearance, curved=not skip)
    passed = report.unique_coordinate_motion or report.planar_unique_coordinate_motion
    if opts.clearance > 0 and passed and real.nominal_parts:
        made = None if ahead is None else ahead.report_for(real.nominal_parts)
        if made is not None:
            return report, made
        # nominal parts have no fillets; cnc3's have their touching tooth rounds
        return report, verify(list(real.nominal_parts), directions=d, gap=0.0, curved=not proc.cnc3)
    return report, None


def failed(run: DesignRun) -> DesignFailed:
    """No valid candidate: the DesignFailed whose result says why for each one tried."""
    if not run.models:
        reason = f"the kinematic stage found no valid contact model ({run.kin.reason})"
    else:
        why = "; ".join(candidate_reason(t) for t in run.tried)
        reason = f"none of {len(run.tried)} candidate(s) gave valid parts: {why}"
    run.record.update(valid=False, reason=reason, verification=None)
    return DesignFailed(reason, DesignResult(parts=[], valid=False, reason=reason, report=None, **run.common()))


def candidate_reason(tried: dict[str, Any]) -> str:
    """One entry of record["candidates_tried"] as the failure line gives it: "seed S #R: result (reason)"."""
    return f"seed {tried['seed']} #{tried['rank'] + 1}: {tried['result']} ({tried['reason']})"


def _stability_step(run: DesignRun) -> tuple:
    """The kept candidate (design_section.choose's tuple, its stability section last): the section its side
    process computed beside the verifications when there is one (then the parts' meshes are dropped, as
    the stability stage's bounding boxes drop them in the parent: later tessellations start from none)."""
    from core.physics import design_section
    from core.physics.geometry import drop_meshes

    opts, d = run.opts, run.inp.directions
    kept = run.valid if opts.rank_stability else run.valid[:1]
    side = run.stability_of.pop(id(kept[0].real), None) if len(kept) == 1 else None
    for other in run.stability_of.values():
        other.cancel()
    run.stability_of.clear()
    if side is not None:
        section = side.result()
        drop_meshes(kept[0].real.parts)
        return (*kept[0], section)
    return design_section.choose(
        kept,
        lambda parts, rep: design_section.design_stability(
            parts, d, opts.up, opts.friction, opts.clearance, contacts=rep.detection
        ),
    )


def record_step(run: DesignRun) -> DesignResult:
    """Step 4: the kept candidate (stability ranking when asked), its labelled parts and the full record."""
    from core.geometry.mass import volume as mass_volume
    from core.io.export import labelled_parts, part_labels

    opts = run.opts
    ts = time.perf_counter()
    rank, _, real, report, nominal, reason, stab = _stability_step(run)
    run.timings["stability"] = time.perf_counter() - ts
    run.timings["total"] = time.perf_counter() - run.t0
    model = real.model  # the teeth actually built, after the realization's repairs
    solids = labelled_parts(list(real.parts), run.inp.part_names or part_labels(len(real.parts)), run.inp.part_colors)
    thin = real.checks.get("thickness", {})
    if thin and not thin["ok"]:
        reason += f"; thin material allowed (--allow-thin) in part(s) {thin['thin_parts']}"
    run.record.update(
        valid=True,
        reason=reason,
        chosen_candidate=rank,
        sphere=model.sphere.to_dict(),
        contact_graph=_contact_graph(run.kin, model),
        interface=model.to_dict(),
        kinematic=run.kin.to_dict(),
        verification=report.to_dict(),
        verification_nominal=nominal.to_dict() if nominal is not None else None,
        realization={"checks": real.checks, "timings": dict(real.timings)},
        thin_material=thin or None,
        parts=[
            {"label": s.label, "color": list(tuple(s.color))[:3], "volume": mass_volume(s), "held": held}
            for s, held in zip(solids, run.record["held"])
        ],
        shape_volume=float(run.inp.loaded.info["volume"]),
        stability=stab,
        holding=run.hold_of[id(real)],
    )
    mach = run.mach_of.get(id(real))  # the chosen candidate's (stability ranking may pick another valid one)
    if mach is not None:
        run.record["machining"] = {"ok": mach.ok, "reason": mach.reason, "volumes": mach.volumes, "check": mach.check}
        for rec, part in zip(mach.per_part, run.record["parts"]):
            part["machining"] = rec
    mesh_parts = None
    if run.inp.loaded.full_triangles is not None:
        from core.io.mesh_parts import mesh_outputs

        mesh_parts, run.record["mesh_outputs"] = mesh_outputs(
            run.inp.loaded.full_triangles, real, run.inp.loaded.info, opts.clearance, opts.fillet
        )
    return DesignResult(
        parts=solids,
        valid=True,
        reason=reason,
        report=report,
        realization=real,
        machining=mach,
        mesh_parts=mesh_parts,
        **run.common(),
    )
