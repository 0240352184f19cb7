"""The design pipeline for partitions beyond cones (core.joints.held_node, core.joints.flat_cross):
realize, check on the final B-rep, report.

Checks, each on the final parts (clearance included): tiling (one valid solid each, volumes sum to the
shape's, or with a clearance no more, and the nominal parts tile it; no two overlap), Algorithm 1 via
core.verify with the requested directions (contacts within gap = clearance; with a clearance the nominal
parts pass too), the measured gaps (core.joints.held_clearance), the finite motion along the
directions, thin material (the rule of every design, core.fabrication.thickness), cnc3 cuttability when
asked (core.joints.held_cnc3: the independent checker core.fabrication.cnc3), and the stability section
of every design (core.physics.design_section).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from core.errors import InputError
from core.fabrication.holding import holding_section
from core.joints.board_joint import board_feature, board_joint_parts
from core.joints.flat_cross import flat_cross_parts
from core.joints.held_cnc3 import held_check, machine_held
from core.joints.held_node import held_node_parts
from core.joints.members import Joint
from core.side_process import SideTask


def _tau(shape, min_thickness=None) -> float:
    """tau (mm) of the thin-material rule: 2 % of the shape's diagonal, or the user's --min-thickness."""
    from core.fabrication.thickness import check_min_thickness, default_tau

    diag = float(shape.bounding_box(optimal=False).diagonal)
    return default_tau(diag) if min_thickness is None else check_min_thickness(min_thickness, diag)


def _thin(parts, shape, meshes, tau: float) -> dict:
    """The thin-material rule of every design (core.fabrication.thickness), input faces credited."""
    from core.fabrication.thickness import thin_material

    return thin_material(parts, shape, tau, meshes=meshes).to_dict()


def _min_feature(joint: Joint, partition: str, tau: float, tool_feature: float, gap: float) -> float:
    """The smallest tooth, wall and column (mm): at least tau (cnc3: and 2R + C), after the clearance (gap mm)
    takes its share; a board joint's by the tool (board_feature: the thin rule, a share, judges its parts)."""
    if partition == "board joint":
        return board_feature(joint, tau, tool_feature, gap)
    return max(tau, tool_feature) + gap


def _options(partition: str, options: dict):
    """The core.design options this partition honours, validated: (process, clearance mm, up); one-line
    refusals for the rest."""
    from core.physics import design_section
    from core.process import make_process

    if float(options.get("fillet") or 0.0) != 0.0:
        raise InputError(
            f"--fillet is not built for a {partition} (a partition beyond cones): its rounds would "
            "have to be checked against the mortises and teeth; leave it at 0"
        )
    if (options.get("stage") or "full") != "full":
        raise InputError(f"a {partition} is designed in one step; use --stage full")
    clearance = float(options.get("clearance") or 0.0)
    if not np.isfinite(clearance) or clearance < 0:
        raise InputError(f"--clearance must be a non-negative number of millimetres, got {clearance}")
    proc = make_process(
        options.get("process") or "default", options.get("tool_radius"), options.get("max_setups"), clearance, 0.0
    )
    up = design_section.check_options(options.get("up"), float(options.get("friction", 0.4)))
    return proc, clearance, up


def _stability(parts, directions, up, friction: float, gap: float, report) -> dict:
    """The design's stability section, as every design gets it (core.physics.design_section)."""
    from core.physics import design_section
    from core.physics.equilibrium import EquilibriumError

    try:
        rep, support = design_section.design_stability(parts, directions, up, friction, gap, contacts=report.detection)
    except EquilibriumError as exc:  # the design stands; its stability is reported as not computed
        return {"support": None, "error": f"not computed: {exc}"}
    return design_section.section(rep, support)


def design_beyond_cones(joint: Joint, partition: str, **options):
    """core.design for a joint the cone partition cannot make; returns a core.pipeline.DesignResult.

    partition: "held node" (a held member without a cone cell) or "flat cross" (four rails in one plane).

    options: core.design's keywords.  Honoured: clearance (gaps of that many mm on every contact:
    core.joints.held_clearance), process="cnc3" with tool_radius / max_setups (held node, flat cross:
    core.joints.held_cnc3), up / friction (the stability section), min_thickness and allow_thin (the
    thin-material rule).  Refused with one line: fillet, a stage other than "full".  The record's
    "kinematic" entry says which partition was used and why.
    """
    import core
    from core.joints.held_clearance import clearance_check
    from core.pipeline import DesignFailed, DesignResult
    from core.geometry.tessellation import part_meshes
    from core.realize.motion_check import finite_motion
    from core.realize.tiling import tiling_check

    proc, gap, up = _options(partition, options)
    tau = _tau(joint.shape, options.get("min_thickness"))
    min_feature = _min_feature(joint, partition, tau, proc.min_feature, gap)
    t0 = time.perf_counter()

    node, nominal_node, problems, cnc3_check = _build(joint, partition, min_feature, proc, gap)
    parts = node.parts
    t_real = time.perf_counter() - t0
    t1 = time.perf_counter()
    # the measured gaps (BRepExtrema, no OCCT thread pool) in a child, beside the other checks
    clear_task = SideTask(clearance_check, nominal_node.parts, parts, gap) if gap > 0 and not problems else None
    volume = float(joint.shape.volume)
    meshes = part_meshes(parts)
    tiling = tiling_check(parts, volume, expect_full=gap == 0 and nominal_node is node, meshes=meshes)  # dogbones
    nominal_tiling = tiling_check(nominal_node.parts, volume) if gap > 0 or nominal_node is not node else None
    motion = finite_motion(parts, node.directions, meshes=meshes)
    thin = _thin(parts, joint.shape, meshes, tau)
    curved = not proc.cnc3  # the mortises' rounds are offsets of each other: judged on the planar contacts
    report = core.verify(parts, directions=node.directions, gap=gap, curved=curved)
    nominal = core.verify(nominal_node.parts, directions=node.directions, gap=0.0, curved=curved) if gap > 0 else None
    rep = report.to_dict()
    checks = (rep, report, nominal, tiling, nominal_tiling, motion)
    # the stability section while the children finish (the checker is the longest of the three, and a core
    # is idle once two are done): computed when the parent's own checks pass, kept only for a valid design
    stable, t_stable = None, 0.0
    if not problems and not _problems(*checks, None, thin, gap, options):
        ts = time.perf_counter()
        stable = _stability(parts, node.directions, up, float(options.get("friction", 0.4)), gap, report)
        t_stable = time.perf_counter() - ts
    clear = clear_task.result() if clear_task is not None else None
    t_check = time.perf_counter() - t1 - t_stable
    problems += _problems(*checks, clear, thin, gap, options)
    mach = _machining(cnc3_check, node, nominal_node, proc, volume, problems)
    valid, reason = not problems, _reason(partition, problems)
    held = [not np.any(row) for row in node.directions]
    record = {
        "valid": valid,
        "reason": reason,
        "stage": "full",
        "held": held,
        "process": proc.to_dict(),
        "directions": node.directions.tolist(),
        "inputs": {"shape": "joint", "clearance": gap},
        "kinematic": node.record,
        "contact_graph": node.record["contact_graph"],
        "verification": rep,
        "verification_nominal": nominal.to_dict() if nominal is not None else None,
        "tiling": tiling,
        "tiling_nominal": nominal_tiling,
        "finite_motion": motion,
        "thin_material": thin,
        "clearance": clear,
        "holding": holding_section(report),  # sliding share and smallest section (docs/design.md section 15)
        "parts": [{"label": p.label, "volume": float(p.volume), "held": h} for p, h in zip(parts, held)],
        "timings": {"realize": t_real, "checks": t_check},
    }
    if valid:
        assert stable is not None  # a valid design passed the parent's own checks
        record["stability"] = stable
        record["timings"]["stability"] = t_stable
    if mach is not None and mach.per_part:
        record["machining"] = {"ok": mach.ok, "reason": mach.reason, "volumes": mach.volumes, "check": mach.check}
        for rec, part in zip(mach.per_part, record["parts"]):
            part["machining"] = rec
    result = DesignResult(
        parts,
        node.directions,
        valid,
        reason,
        report,
        record,
        stage="full",
        shape=joint.shape,
        machining=mach if valid else None,
    )
    if not valid:
        raise DesignFailed(reason, result)
    return result


def _reason(partition: str, problems: list[str]) -> str:
    """The design's one-line verdict: valid, or its problems."""
    if problems:
        return "; ".join(problems)
    return (
        f"valid: unique coordinate motion along the requested directions ({partition} partition, verified on "
        "the final B-rep)"
    )


def _machining(cnc3_check, node, nominal_node, proc, volume: float, problems: list[str]):
    """The cnc3 verdict (machine_held) when every other check passed, its reason added to problems if it
    fails; None without cnc3 or when the design already failed (the checker's child is then stopped)."""
    if cnc3_check is None:
        return None
    if problems:
        cnc3_check.cancel()
        return None
    mach = machine_held(node, nominal_node.parts, proc, volume, cnc3_check)
    if not mach.ok:
        problems.append(mach.reason)
    return mach


def _build(joint: Joint, partition: str, min_feature: float, proc, gap: float):
    """(node, nominal node, problems, cnc3 check): the partition built with the clearance gap (mm), and
    without it for the nominal checks; a held member whose offset fails is built without it and the failure
    becomes a problem (a failed design, not bad input).  With cnc3 the checker (held_check) starts on the
    final parts as soon as they stand, beside the nominal build (docs/design.md 17.17)."""
    from core.joints.held_clearance import ClearanceError

    tool_radius = proc.tool_radius
    if partition == "board joint":  # one pass: its exact parts are the nominal ones (no gap, no dogbones)
        node = board_joint_parts(joint, min_feature, tool_radius, gap)
        nominal = node if node.nominal_parts is None else replace(node, parts=node.nominal_parts)
        return node, nominal, [], _start_checker(node, joint, proc, [])

    shared: dict = {}  # the held node's clearance-independent pieces, made by the first build only

    def build(clearance: float, nominal_only: bool = False):
        if partition == "held node":
            return held_node_parts(joint, min_feature, tool_radius, clearance, shared=shared, nominal_only=nominal_only)
        return flat_cross_parts(joint, min_feature, clearance=clearance, tool_radius=tool_radius)

    problems = []
    try:
        node = build(gap)
    except ClearanceError as exc:  # the held member's offset failed: a failed design, not bad input
        problems.append(str(exc))
        node = build(0.0)
    check = _start_checker(node, joint, proc, problems)
    try:
        nominal_node = build(0.0, nominal_only=True) if (gap > 0 or any(node.dogbones or [])) and not problems else node
    except BaseException:  # the design stops here: so does the checker's child
        if check is not None:
            check.cancel()
        raise
    if nominal_node.nominal_parts is not None:  # gap 0, housed beams' rounded arrises: the nominal parts lack them
        nominal_node = replace(nominal_node, parts=nominal_node.nominal_parts)
    return node, nominal_node, problems, check


def _start_checker(node, joint: Joint, proc, problems: list[str]):
    """The cnc3 checker on the final parts in a forked child (held_check: it meshes its own copies
    single-threaded and never runs a boolean); None without cnc3 or when the build already failed."""
    return held_check(node, joint.shape, proc) if proc.cnc3 and not problems else None


def _problems(
    rep: dict, report, nominal, tiling, nominal_tiling, motion, clear, thin, gap: float, options
) -> list[str]:
    """Why the final parts are not a valid design (one line each; none: valid): Algorithm 1 on the
    final and the nominal parts, tiling, finite motion, clearance gaps (mm), thin material (unless
    options allow_thin)."""
    problems = []
    if not rep["unique_coordinate_motion"] or rep.get("matches_directions") is not True:
        problems.append(f"Algorithm 1 on the final B-rep: {report.reason}")
    if nominal is not None and (
        not nominal.unique_coordinate_motion or nominal.to_dict().get("matches_directions") is not True
    ):
        problems.append(f"Algorithm 1 on the nominal parts (no clearance): {nominal.reason}")
    for name, til in (("", tiling), ("nominal ", nominal_tiling)):
        if til is not None and not til["ok"]:
            problems.append(f"the {name}parts do not tile the shape (volume error {til['volume_rel_error']:.3g})")
    if not motion["ok"]:
        problems.append(f"the finite motion collides ({len(motion['collisions'])} sampled collisions)")
    if clear is not None and not clear["ok"]:
        problems.append(f"the clearance gaps are {clear['min_distance_mm']:.4g} mm, not {gap:g} mm")
    if not thin["ok"] and not options.get("allow_thin"):
        problems.append(f"thin material: {thin['where']}")
    return problems
