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

import inspect
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from core import api_args
from core.errors import InputError
from core.kinematic_design.thin_aware import thin_aware_centre
from core.limits import check_part_count
from core.versions import versions

STAGES = ("kinematic", "full")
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
    report:     the MotionReport of the final geometry (None if nothing was realized).
    record:     the design.json dict (inputs, directions, sphere, contact graph, interfaces, timings,
                verification, versions).
    kinematic, realization, shape, shape_info: the stage results, for scripts that want more.
    """

    parts: list
    directions: np.ndarray
    valid: bool
    reason: str
    report: Any
    record: dict[str, Any]
    stage: str = "full"
    kinematic: Any = None
    realization: Any = None
    shape: Any = None
    shape_info: dict[str, Any] = field(default_factory=dict)
    machining: Any = None  # core.process.cnc3.Machining of a cnc3 design
    mesh_parts: Any = None  # core.io.mesh_parts.MeshParts: a mesh input's parts at full resolution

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


def resolve_directions(directions=None, preset: str | None = None, parts: int | None = None) -> tuple[np.ndarray, dict]:
    """Exactly one of explicit directions, a preset name, or a part count -> ((K, 3) array, source info)."""
    from core.model.cones import check_directions

    given = [x is not None for x in (directions, preset, parts)]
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


# ---------------------------------------------------------------------------------------- stage calls


def _call(func, *args, **kwargs):
    """Call a stage with the keyword arguments it accepts (stages may not take every option)."""
    params = inspect.signature(func).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return func(*args, **kwargs)
    return func(*args, **{k: v for k, v in kwargs.items() if k in params})


def _candidate_models(kin) -> list:
    """The ranked candidate interface models of a KinematicResult (best first)."""
    cands = list(getattr(kin, "candidates", None) or [])
    models = [getattr(c, "model", c) for c in cands]
    best = getattr(kin, "model", None)
    if best is not None and not any(m is best for m in models):
        models.insert(0, best)
    return models


def _accept(final, nominal, real, clearance: float, fillet: float, rounds: bool = False) -> tuple[bool, str]:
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
    if ok and final.extra.get("curved_contacts") == "not analysed":
        reason += (
            f" (on the planar contacts; the curved {'tooth rounds' if rounds else 'fillet faces'} "
            "within the clearance gap are not contacts)"
        )
    if ok and nominal is not None and not nominal.unique_coordinate_motion:
        return False, f"nominal parts: {nominal.reason}"
    motion = (getattr(real, "checks", None) or {}).get("finite_motion")
    if ok and isinstance(motion, dict) and motion.get("ok") is False:
        return False, f"parts collide along the disassembly path: {motion.get('collisions')}"
    return ok, reason


def _skip_curved(clearance: float, fillet: float, process) -> bool:
    """Do the final parts' curved faces come only from rounds the design made (see _accept)?"""
    return process.cnc3 or (clearance > 0 and fillet > 0)


def _contact_graph(kin, model) -> list[list[int]]:
    """Neighbouring part pairs (0-based): the kinematic stage's graph, else the model's pairs."""
    graph = getattr(kin, "contact_graph", None)
    if graph:
        return [[int(a), int(b)] for a, b in graph]
    return [[p.i, p.j] for p in getattr(model, "pairs", [])]


def _model_dict(model) -> dict[str, Any] | None:
    return model.to_dict() if model is not None and hasattr(model, "to_dict") else None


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


def _sd(x):
    return x.to_dict() if x is not None and hasattr(x, "to_dict") else x


# ------------------------------------------------------------------------------------------- pipeline


def design(
    shape,
    directions=None,
    *,
    preset: str | None = None,
    parts: int | None = None,
    max_faces: int = 3,
    seed: int = 0,
    clearance: float = 0.0,
    fillet: float = 0.0,
    protect=None,
    units: str = "mm",
    stage: str = "full",
    mesh_faces: int | None = 5000,
    allow_self_intersection: bool = False,
    max_candidates: int | None = None,
    kinematic_retries: int = 1,
    mode: str = "fast",
    process: str = "default",
    tool_radius: float | None = None,
    max_setups: int | None = None,
    labels=None,
    colors=None,
    sphere=None,
    up=None,
    friction: float = 0.4,
    rank_stability: bool = False,
    min_thickness: float | None = None,
    allow_thin: bool = False,
) -> DesignResult:
    """Design a coordinate-motion assembly of `shape`.

    shape:      file path (STEP/BREP/STL/OBJ/PLY), built-in name (sphere, torus, bowl, ...) or a solid.
    directions: (K, 3) disassembly directions in part order; or `preset` (planar3, tetra4, octa6, sphereN)
                or `parts` (K evenly spread directions).  Exactly one of the three.
    max_faces:  largest number of sliding faces per neighbouring pair the kinematic search may use (paper M).
    seed:       random seed of the kinematic search (same seed, same result).
    clearance:  mm of play between mating faces (each face moved back by clearance/2).
    fillet:     mm radius for the edges where rounding keeps the motion (skipped edges are reported).
    protect:    protected regions for the kinematic stage (passed through).
    units:      unit of mesh/BREP files (mm, cm, m, in).  mesh_faces: decimation target for meshes.
    stage:      "full" (B-rep parts) or "kinematic" (contact model only).
    mode:       kinematic search: "fast" (default) or "de" (the paper's differential evolution).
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
    Returns a DesignResult; raises InputError on bad input and DesignFailed when no candidate is valid.
    """
    # stage modules are imported before the clock starts: the timings measure work, not imports
    import build123d  # noqa: F401

    from core.kinematic_design.kinematic import design_kinematic
    from core.model.cones import held_parts
    from core.io.export import labelled_parts, part_labels
    from core.io.shape_input import load_shape
    from core.realize import RealizationError, name_parts, realize
    from core.fabrication.holding import HOLD_CANDIDATES, holding_key, holding_section
    from core.physics import design_section
    from core.verifier import verify

    t0 = time.perf_counter()
    clearance, fillet = api_args.number("clearance", clearance), api_args.number("fillet", fillet)
    max_faces, seed = api_args.whole("max_faces", max_faces), api_args.whole("seed", seed)
    stage, mode, units = (api_args.text(n, v) for n, v in (("stage", stage), ("mode", mode), ("units", units)))
    up = design_section.check_options(up, friction)
    if stage not in STAGES:
        raise InputError(f"unknown stage {stage!r}; use one of {', '.join(STAGES)}")
    for name, val in (("clearance", clearance), ("fillet", fillet)):
        if not np.isfinite(val) or val < 0:
            raise InputError(f"--{name} must be a non-negative number of millimetres, got {val}")
    if isinstance(max_faces, bool) or int(max_faces) != max_faces or max_faces < 2:
        raise InputError(f"--max-faces must be a whole number >= 2 (faces per pair), got {max_faces}")
    from core.process import make_process

    proc = make_process(process, tool_radius, max_setups, float(clearance), float(fillet))
    d, dir_source = resolve_directions(directions, preset, parts)
    part_names, part_colors = _part_styles(labels, colors, len(d))
    solid, info = load_shape(
        shape, units=units, max_faces=mesh_faces, allow_self_intersection=allow_self_intersection, keep_mesh=True
    )
    # a mesh input's solid has exactly these triangles: the kinematic stage probes them directly, which
    # skips re-tessellating thousands of B-rep faces (bunny: init 3.4 s -> 0.6 s, same sphere and result)
    probe_shape = info.pop("triangles", None) or solid
    if min_thickness is not None:  # refused before the search, not after it
        from core.fabrication.thickness import check_min_thickness

        min_thickness = check_min_thickness(min_thickness, solid.bounding_box(optimal=False).diagonal)
    full_mesh = info.pop("full_triangles", None)
    t_load = time.perf_counter()
    # cone faces grazing the surface leave thin material no tooth repairs: move the centre first
    sphere, centre_search = thin_aware_centre(solid, probe_shape, d, min_thickness, sphere=sphere, protect=protect)
    kin = _call(
        design_kinematic,
        probe_shape,
        d,
        max_faces=int(max_faces),
        seed=int(seed),
        protect=protect,
        mode=mode,
        min_feature=proc.min_feature,
        tau=min_thickness,
        sphere=sphere,
    )
    t_kin = time.perf_counter()
    kin_t = dict(getattr(kin, "timings", {}) or {})
    timings: dict[str, float] = {
        "load": t_load - t0,
        "init": float(kin_t.get("init", 0.0)),
        "kinematic": float(kin_t.get("kinematic", (t_kin - t_load) - float(kin_t.get("init", 0.0)))),
    }
    timings["init"] += (centre_search or {}).get("seconds", 0.0)  # choosing the centre is initialisation
    inputs = {
        "shape": str(shape) if isinstance(shape, (str, os.PathLike)) else f"<{type(shape).__name__}>",
        "shape_info": info,
        "directions_source": dir_source,
        "max_faces": int(max_faces),
        "seed": int(seed),
        "clearance": float(clearance),
        "fillet": float(fillet),
        "protect": protect,
        "units": units,
        "stage": stage,
        "mesh_faces": mesh_faces,
        "mode": mode,
        "min_thickness": min_thickness,
        "allow_thin": bool(allow_thin),
    }
    if proc.cnc3:
        inputs["process"] = proc.to_dict()
    models = _candidate_models(kin)
    best_model = models[0] if models else None
    record: dict[str, Any] = {
        "format": "coordasm-design/1",
        "inputs": inputs,
        "directions": d.tolist(),
        "held": held_parts(d),  # per part: zero direction, the part stays put
        "sphere": _sd(getattr(best_model, "sphere", None)),
        "contact_graph": _contact_graph(kin, best_model),
        "interface": _model_dict(best_model),
        "kinematic": _sd(kin),
        "versions": versions(),
    }
    record["centre_search"] = centre_search  # None: the user gave the centre or protected regions
    common = dict(directions=d, record=record, kinematic=kin, shape=solid, shape_info=info, stage=stage)
    run_seed = int(seed)

    if stage == "kinematic":
        kin_valid = bool(getattr(kin, "valid", best_model is not None))
        reason = getattr(kin, "reason", None) or ("kinematic model found" if kin_valid else "no valid contact model")
        timings["total"] = time.perf_counter() - t0
        record.update(timings=timings, valid=kin_valid, reason=reason, verification=_sd(getattr(kin, "report", None)))
        result = DesignResult(parts=[], valid=kin_valid, reason=reason, report=getattr(kin, "report", None), **common)
        if not kin_valid:
            raise DesignFailed(f"kinematic stage found no valid contact model: {reason}", result)
        return result

    tried: list[dict[str, Any]] = []
    t_real = t_ver = 0.0
    chosen = None
    valid_found: list = []
    rounds = 0
    mach = None
    mach_of: dict[int, Any] = {}  # cnc3: the machining record of each valid candidate's realization
    hold_of: dict[int, Any] = {}  # each valid candidate's holding section (core.fabrication.holding)
    stop = False
    while True:
        limit = len(models) if max_candidates is None else min(len(models), int(max_candidates))
        for rank, model in enumerate(models[:limit]):
            ta = time.perf_counter()
            label = {"seed": run_seed, "rank": rank}
            try:
                real = _call(
                    realize,
                    solid,
                    model,
                    clearance=float(clearance),
                    fillet=float(fillet),
                    input_checked=True,
                    tooth_corner=proc.tooth_corner,
                    min_thickness=min_thickness,
                    allow_thin=bool(allow_thin),
                )
            except RealizationError as exc:
                t_real += time.perf_counter() - ta
                tried.append({**label, "result": "realization failed", "reason": str(exc)})
                continue
            name_parts(real)  # "part 1" .. and palette colours: the verification reports name them
            tb = time.perf_counter()
            t_real += tb - ta
            skip = _skip_curved(clearance, fillet, proc)
            report = verify(list(real.parts), directions=d, gap=float(clearance), curved=not skip)
            nominal = None
            passed = report.unique_coordinate_motion or report.extra.get("planar_unique_coordinate_motion")
            if clearance > 0 and passed and getattr(real, "nominal_parts", None):
                # nominal parts have no fillets; cnc3's have their touching tooth rounds
                nominal = verify(list(real.nominal_parts), directions=d, gap=0.0, curved=not proc.cnc3)
            ok, why = _accept(report, nominal, real, clearance, fillet, rounds=proc.cnc3)
            entry = {**label, "result": "valid" if ok else "verification failed", "reason": why}
            if nominal is not None:
                entry["nominal_reason"] = nominal.reason
            if ok and proc.cnc3:
                from core.process.cnc3 import machine

                mach = machine(real, solid, proc, float(info["volume"]))
                if not mach.ok:
                    ok, stop = False, mach.stop
                    entry.update(result="not cuttable", reason=mach.reason)
            t_ver += time.perf_counter() - tb
            tried.append(entry)
            if ok:
                valid_found.append((rank, model, real, report, nominal, why))
                mach_of[id(real)] = mach
                hold_of[id(real)] = holding_section(report)
                entry["sliding_share"] = hold_of[id(real)]["sliding_share"]
                wanted = design_section.RANK_CANDIDATES if rank_stability else 1
                if len(valid_found) >= max(wanted, HOLD_CANDIDATES):
                    break
            if stop:  # the setup count comes from the directions: no other candidate can do better
                break
        if valid_found:
            # the face-holding one first (sliding share, then tooth section); stability ranking, when
            # asked, decides among them and keeps this order on ties (docs/design.md section 15)
            valid_found.sort(key=lambda v: holding_key(hold_of[id(v[2])]))
            chosen = valid_found[0]
        if chosen is not None or stop or rounds >= kinematic_retries or not models:
            break
        # every candidate of this search failed on the real geometry: search again with other seeds
        rounds += 1
        run_seed = int(seed) + SEED_STRIDE * rounds
        tk = time.perf_counter()
        kin = _call(
            design_kinematic,
            probe_shape,
            d,
            max_faces=int(max_faces),
            seed=run_seed,
            protect=protect,
            mode=mode,
            min_feature=proc.min_feature,
            tau=min_thickness,
            sphere=sphere,
        )
        timings["kinematic"] += time.perf_counter() - tk
        models = _candidate_models(kin)
        record["kinematic_reruns"] = record.get("kinematic_reruns", []) + [_sd(kin)]
    timings.update(realize=t_real, verify=t_ver, total=time.perf_counter() - t0)
    record.update(timings=timings, candidates_tried=tried)

    if chosen is None:
        if not models:
            reason = f"the kinematic stage found no valid contact model ({getattr(kin, 'reason', 'no candidates')})"
        else:
            why = "; ".join(f"seed {t['seed']} #{t['rank'] + 1}: {t['result']} ({t['reason']})" for t in tried)
            reason = f"none of {len(tried)} candidate(s) gave valid parts: {why}"
        record.update(valid=False, reason=reason, verification=None)
        result = DesignResult(parts=[], valid=False, reason=reason, report=None, **common)
        raise DesignFailed(reason, result)

    ts = time.perf_counter()
    rank, model, real, report, nominal, reason, stab = design_section.choose(
        valid_found if rank_stability else valid_found[:1],
        lambda parts, rep: design_section.design_stability(
            parts, d, up, friction, float(clearance), contacts=rep.detection
        ),
    )
    timings["stability"] = time.perf_counter() - ts
    timings["total"] = time.perf_counter() - t0
    common["kinematic"] = kin  # the search whose candidate was built (a rerun's, if there was one)
    model = getattr(real, "model", None) or model  # the teeth actually built, after the realization's repairs
    solids = labelled_parts(list(real.parts), part_names or part_labels(len(real.parts)), part_colors)
    thin = real.checks.get("thickness", {})
    if thin and not thin["ok"]:
        reason += f"; thin material allowed (--allow-thin) in part(s) {thin['thin_parts']}"
    record.update(
        valid=True,
        reason=reason,
        chosen_candidate=rank,
        sphere=_sd(model.sphere),
        contact_graph=_contact_graph(kin, model),
        interface=_model_dict(model),
        kinematic=_sd(kin),
        verification=report.to_dict(),
        verification_nominal=nominal.to_dict() if nominal is not None else None,
        realization={"checks": _sd(getattr(real, "checks", None)), "timings": dict(getattr(real, "timings", {}) or {})},
        thin_material=thin or None,
        parts=[
            {"label": s.label, "color": list(tuple(s.color))[:3], "volume": float(s.volume), "held": held}
            for s, held in zip(solids, record["held"])
        ],
        shape_volume=float(info["volume"]),
        stability=stab,
        holding=hold_of[id(real)],
    )
    mach = mach_of.get(id(real))  # the chosen candidate's (stability ranking may pick another valid one)
    if mach is not None:
        record["machining"] = {"ok": mach.ok, "reason": mach.reason, "volumes": mach.volumes, "check": mach.check}
        for rec, part in zip(mach.per_part, record["parts"]):
            part["machining"] = rec
    mesh_parts = None
    if full_mesh is not None:
        from core.io.mesh_parts import mesh_outputs

        mesh_parts, record["mesh_outputs"] = mesh_outputs(full_mesh, real, info, clearance, fillet)
    return DesignResult(
        parts=solids,
        valid=True,
        reason=reason,
        report=report,
        realization=real,
        machining=mach,
        mesh_parts=mesh_parts,
        **common,
    )
