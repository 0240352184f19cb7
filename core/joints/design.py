"""`design_members`: the design pipeline on a joint of members (one part per member, labels and colours kept).

    core.design([beam_a, beam_b, "post.step"], directions=None, clearance=0.2)

Each item is a core.joints.Member, a build123d Solid or a STEP/BREP file with one solid (label: the solid's
name in the file, else the file stem; colour: the file's colour, if any).
"""

from __future__ import annotations

import os
from pathlib import Path

import build123d as bd
import numpy as np

from core.joints.board_joint import BOARD_WHY, BoardJointError, board_route
from core.joints.flat_cross import is_flat_cross
from core.joints.held_node import HeldNodeError, houses_beams, needs_held_node
from core.joints.members import Joint, Member, MemberError, as_member, check_tool_fits, joint_from_members


def _named_solids(shape: bd.Shape) -> list[bd.Solid]:
    """The solids of an imported shape, each carrying the nearest label and colour on the way down."""
    if isinstance(shape, bd.Solid):
        return [shape]
    out = []
    for child in getattr(shape, "children", ()) or ():
        for s in _named_solids(child):
            if not (isinstance(s.label, str) and s.label.strip()) and isinstance(child.label, str):
                s.label = child.label
            if getattr(s, "color", None) is None and getattr(child, "color", None) is not None:
                s.color = child.color
            out.append(s)
    if not out:
        out = list(shape.solids())
    return out


def load_member(path: str | os.PathLike, k: int, units: str = "mm") -> Member:
    """Member k (0-based) from a STEP or BREP file holding one solid.  units: what one unit of a BREP file is
    (a STEP file carries its own unit and is read in mm)."""
    from core.io.parts import _from_file, real_label  # one place checks existence, type and readability
    from core.io.quiet import kernel_chatter
    from core.io.units import unit_scale

    p = Path(path)
    scale = unit_scale(units)
    _from_file(p)
    step = p.suffix.lower() in (".step", ".stp")
    with kernel_chatter():  # the file was read once already: what the reader says now is no news
        shape = bd.import_step(str(p)) if step else bd.import_brep(str(p))
    solids = _named_solids(shape)
    if len(solids) != 1:
        raise MemberError(f"member {k + 1}: {p} holds {len(solids)} solids; give one member (one solid) per file")
    s = solids[0] if step or scale == 1.0 else _scaled(solids[0], scale)
    label = real_label(s.label) or p.stem  # a writer's generic "COMPOUND" is no name
    color = tuple(s.color)[:3] if getattr(s, "color", None) is not None else None
    return Member(s, label, color)


def _scaled(solid: bd.Solid, scale: float) -> bd.Solid:
    """solid scaled by scale about the origin, its label and colour kept."""
    out = solid.scale(scale)
    out.label, out.color = solid.label, solid.color
    return out


def members_of(items, units: str = "mm") -> list[Member]:
    """Members from Members, Solids and file paths (BREP files in `units`), in order."""
    if isinstance(items, (str, os.PathLike)) or not isinstance(items, (list, tuple)):
        raise MemberError("give the members as a list (Members, build123d Solids or STEP file paths)")
    return [
        load_member(it, k, units) if isinstance(it, (str, os.PathLike)) else as_member(it, k)
        for k, it in enumerate(items)
    ]


def design_members(members, directions=None, *, joint: Joint | None = None, **options):
    """core.design on the members' union: directions default to the member axes (Joint.why says why).

    joint:   joint_from_members(members, directions) when the caller has built it already (the workbench's
             kept_defaults does), so the members are not fused again.
    options: core.design's keyword options (clearance, fillet, seed, stage, ...); not preset/parts.
    The DesignResult's record gets "members" (labels, directions, why); its parts are in member order.
    """
    from core.pipeline import design

    for bad in ("preset", "parts", "labels", "colors"):
        if options.get(bad) is not None:
            raise MemberError(f"{bad} cannot be given for a joint of members: it has one part per member")
        options.pop(bad, None)
    items = members_of(members, options.get("units", "mm"))
    if joint is None:
        joint = joint_from_members(items, directions)
    if options.get("tool_radius") is not None:  # the cnc3 process: the tool must fit every member's section
        check_tool_fits(joint, float(options["tool_radius"]))
    boards, not_boards = board_route(joint, options)  # boards meeting at their edges: fingers and keys
    if boards is not None:
        try:
            return _beyond_cones(boards, "board joint", options)
        except BoardJointError as exc:  # the boards cannot take them: the cone route, with the reason
            not_boards = f"not a board joint: {exc}"
    if not_boards is not None and any(w.startswith(BOARD_WHY) for w in joint.why):
        joint = joint_from_members(items, directions, board_joint=False)  # the cone route: the member axes
    if needs_held_node(joint.directions):  # the held member has no cone cell: partition beyond cones
        return _beyond_cones(joint, "held node", options)
    housing = None
    if houses_beams(joint):  # a held post with its beams on one side: housed, interfaces on member faces
        try:
            return _beyond_cones(joint, "held node", options)
        except HeldNodeError as exc:  # the housings do not fit (a post as wide as its beams): cone cells
            housing = f"not housed: {exc}"
    if is_flat_cross(joint.directions):  # four rails in a plane: the cone graph is flexible
        return _beyond_cones(joint, "flat cross", options)
    if options.get("sphere") is None and joint.node is not None:
        # cones centred where the members meet (part i stays near member i), moved along a member's axis
        # when the cone faces there leave thin material (a held post's diagonal plane through its edge)
        options["sphere"] = node_centre(joint, options.get("min_thickness"))
    return _finish(
        joint,
        lambda: design(joint.shape, joint.directions, labels=joint.labels, colors=joint.colors, **options),
        housing,
        not_boards,
    )


NODE_SHIFTS = (0.75, 1.0, 1.5, 2.0)  # node moves tried, in member sections along each moving member's axis


def node_centre(joint: Joint, min_thickness=None) -> np.ndarray:
    """The cone centre of a joint: its node, or the nearest of node + s x section x axis_k (s in
    NODE_SHIFTS, moving members k, inside the union) whose bare cone faces keep the thin-material rule
    (core.realize.thin_prescreen.sliver_free_centre); the node when none does."""
    from core.fabrication.thickness import check_min_thickness, default_tau
    from core.realize.thin_prescreen import sliver_free_centre

    diag = joint.shape.bounding_box(optimal=False).diagonal
    tau = default_tau(diag) if min_thickness is None else check_min_thickness(min_thickness, diag)
    moves = sorted(
        (
            (s * f.section, k)
            for s in NODE_SHIFTS
            for k, f in enumerate(joint.frames)
            if np.linalg.norm(joint.directions[k]) > 0
        ),
        key=lambda m: m[0],
    )
    shifted = [joint.node + dist * joint.directions[k] / np.linalg.norm(joint.directions[k]) for dist, k in moves]
    centres = [joint.node] + [c for c in shifted if joint.shape.is_inside(tuple(c))]
    return sliver_free_centre(joint.shape, joint.directions, centres, tau)[0]


def _beyond_cones(joint: Joint, partition: str, options):
    from core.joints.held_design import design_beyond_cones

    return _finish(joint, lambda: design_beyond_cones(joint, partition, **options))


def _finish(joint: Joint, run, housing: str | None = None, board: str | None = None):
    """Run a design and put the members' record into its result (also into a failed one); housing: why a
    held post's beams were not housed (record["members"]["housing"]); board: why boards got no board joint
    (record["members"]["board_joint"])."""
    from core.pipeline import DesignFailed

    members = joint.to_dict() | ({"housing": housing} if housing else {}) | ({"board_joint": board} if board else {})
    try:
        result = run()
    except DesignFailed as exc:
        exc.result.record["members"] = members
        exc.result.record.setdefault("inputs", {})["directions_source"] = joint.directions_source()
        raise
    result.record["members"] = members
    result.record["inputs"]["directions_source"] = joint.directions_source()  # not the pipeline's "explicit"
    result.record["inputs"]["shape"] = f"joint of {len(joint.labels)} members: {', '.join(joint.labels)}"
    return result
