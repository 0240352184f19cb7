"""`design_members`: the design pipeline on a joint of members (one part per member, labels and colours kept).

    core.design([beam_a, beam_b, "post.step"], directions=None, clearance=0.2)

Each item is a core.joints.Member, a build123d Solid or a STEP/BREP file with one solid (label: the solid's
name in the file, else the file stem; colour: the file's colour, if any).
"""
from __future__ import annotations

import os
from pathlib import Path

import build123d as bd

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


def load_member(path: str | os.PathLike, k: int) -> Member:
    """Member k (0-based) from a STEP or BREP file holding one solid."""
    from core.io.parts import _from_file  # one place checks existence, type and readability of part files

    p = Path(path)
    _from_file(p)
    shape = bd.import_step(str(p)) if p.suffix.lower() in (".step", ".stp") else bd.import_brep(str(p))
    solids = _named_solids(shape)
    if len(solids) != 1:
        raise MemberError(f"member {k + 1}: {p} holds {len(solids)} solids; give one member (one solid) per file")
    s = solids[0]
    label = s.label.strip() if isinstance(s.label, str) and s.label.strip().upper() not in ("", "SOLID") else p.stem
    color = tuple(s.color)[:3] if getattr(s, "color", None) is not None else None
    return Member(s, label, color)


def members_of(items) -> list[Member]:
    """Members from Members, Solids and file paths, in order."""
    if isinstance(items, (str, os.PathLike)) or not isinstance(items, (list, tuple)):
        raise MemberError("give the members as a list (Members, build123d Solids or STEP file paths)")
    return [load_member(it, k) if isinstance(it, (str, os.PathLike)) else as_member(it, k)
            for k, it in enumerate(items)]


def design_members(members, directions=None, **options):
    """core.design on the members' union: directions default to the member axes (Joint.why says why).

    options: core.design's keyword options (clearance, fillet, seed, stage, ...); not preset/parts.
    The DesignResult's record gets "members" (labels, directions, why); its parts are in member order.
    """
    from core.pipeline import DesignFailed, design

    for bad in ("preset", "parts", "labels", "colors"):
        if options.get(bad) is not None:
            raise MemberError(f"{bad} cannot be given for a joint of members: it has one part per member")
        options.pop(bad, None)
    joint: Joint = joint_from_members(members_of(members), directions)
    if options.get("tool_radius") is not None:  # the cnc3 process: the tool must fit every member's section
        check_tool_fits(joint, float(options["tool_radius"]))
    if options.get("sphere") is None and joint.node is not None:
        options["sphere"] = joint.node  # cones centred where the members meet: part i stays near member i
    try:
        result = design(joint.shape, joint.directions, labels=joint.labels, colors=joint.colors, **options)
    except DesignFailed as exc:
        exc.result.record["members"] = joint.to_dict()
        raise
    result.record["members"] = joint.to_dict()
    result.record["inputs"]["shape"] = f"joint of {len(joint.labels)} members: {', '.join(joint.labels)}"
    return result
