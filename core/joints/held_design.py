"""The design pipeline for partitions beyond cones (core.joints.held_node, core.joints.flat_cross):
realize, check on the final B-rep, report.

Checks, each on the realized parts: tiling (one valid solid each, volumes sum to the shape's, no two
overlap), Algorithm 1 via core.verify with the requested directions (unique coordinate motion, on
contacts found on the B-rep), the finite motion along the directions, and thin material: per part,
the rule of every design (core.fabrication.thickness: the share of surface thinner than tau may exceed the
input's own by at most 2 percentage points).
"""
from __future__ import annotations

import time

import numpy as np

from core.errors import InputError
from core.joints.flat_cross import flat_cross_parts
from core.joints.held_node import held_node_parts
from core.joints.members import Joint

PARTITIONS = {"held node": held_node_parts, "flat cross": flat_cross_parts}



def _tau(shape, min_thickness=None) -> float:
    """tau (mm) of the thin-material rule: 2 % of the shape's diagonal, or the user's --min-thickness."""
    from core.fabrication.thickness import check_min_thickness, default_tau

    diag = float(shape.bounding_box(optimal=False).diagonal)
    return default_tau(diag) if min_thickness is None else check_min_thickness(min_thickness, diag)


def _thin(parts, shape, meshes, tau: float) -> dict:
    """The thin-material rule of every design (core.fabrication.thickness), input faces credited."""
    from core.fabrication.thickness import thin_material
    from core.realize.fabrication import cut_faces

    flags = [cut_faces(p, shape, 1e-4 * tau) for p in parts]
    return thin_material(parts, shape, tau, meshes=meshes, cut_faces=flags).to_dict()


def design_beyond_cones(joint: Joint, partition: str, **options):
    """core.design for a joint the cone partition cannot make; returns a core.pipeline.DesignResult.

    partition: "held node" (a held member without a cone cell) or "flat cross" (four rails in one plane).

    options: core.design's keywords (allow_thin writes a design that breaks the thin-material rule, and
    the record's "thin" entry says where); clearance and fillet must be 0 (not built for this partition yet),
    stage must be "full".  The record's "kinematic" entry says which partition was used and why.
    """
    import core
    from core.pipeline import DesignFailed, DesignResult
    from core.realize.motion_check import finite_motion, part_meshes
    from core.realize.tiling import tiling_check

    for name in ("clearance", "fillet"):
        if float(options.get(name) or 0.0) != 0.0:
            raise InputError(f"--{name} is not available for a {partition} (a partition beyond cones); leave "
                             "it at 0")
    if (options.get("stage") or "full") != "full":
        raise InputError(f"a {partition} is designed in one step; use --stage full")
    if options.get("tool_radius") is not None or options.get("process") not in (None, "default"):
        raise InputError(f"the cnc3 process is not available for a {partition} yet; design it in the "
                         "default process (no process or tool radius)")
    tau = _tau(joint.shape, options.get("min_thickness"))
    t0 = time.perf_counter()
    node = PARTITIONS[partition](joint, tau)   # every tooth, wall and column at least tau
    t_real = time.perf_counter() - t0
    t1 = time.perf_counter()
    meshes = part_meshes(node.parts)
    tiling = tiling_check(node.parts, float(joint.shape.volume), meshes=meshes)
    motion = finite_motion(node.parts, node.directions, meshes=meshes)
    thin = _thin(node.parts, joint.shape, meshes, tau)
    report = core.verify(node.parts, directions=node.directions)
    t_check = time.perf_counter() - t1
    rep = report.to_dict()
    problems = []
    if not rep["unique_coordinate_motion"] or rep.get("matches_directions") is not True:
        problems.append(f"Algorithm 1 on the final B-rep: {report.reason}")
    if not tiling["ok"]:
        problems.append(f"the parts do not tile the shape (volume error {tiling['volume_rel_error']:.3g})")
    if not motion["ok"]:
        problems.append(f"the finite motion collides ({len(motion['collisions'])} sampled collisions)")
    if not thin["ok"] and not options.get("allow_thin"):
        problems.append(f"thin material: {thin['where']}")
    valid = not problems
    reason = (f"valid: unique coordinate motion along the requested directions ({partition} partition, "
              "verified on the final B-rep)") if valid else "; ".join(problems)
    held = [not np.any(row) for row in node.directions]
    record = {"valid": valid, "reason": reason, "stage": "full", "held": held,
              "directions": node.directions.tolist(), "inputs": {"shape": "joint"},
              "kinematic": node.record, "contact_graph": node.record["contact_graph"],
              "verification": rep, "tiling": tiling, "finite_motion": motion, "thin": thin,
              "parts": [{"label": p.label, "volume": float(p.volume), "held": h} for p, h in zip(node.parts, held)],
              "timings": {"realize": t_real, "checks": t_check}}
    result = DesignResult(node.parts, node.directions, valid, reason, report, record, stage="full",
                          shape=joint.shape)
    if not valid:
        raise DesignFailed(reason, result)
    return result
