"""`make_joint`: a coordinate-motion assembly from 2-6 member solids (beams, boards) that meet.

    asm = coordasm_wb.make_joint([rail, post])            # directions: the member axes (core.joints)
    asm = coordasm_wb.make_joint([rail, post], [(1, 0, 0), (0, 0, 0)])   # the post stays put

One part per member, in member order: the assembly's shape is the members' union, each part keeps its
member's Label (prefixed by the assembly's) and ShapeColor, and the members are hidden, not deleted.
"""

from __future__ import annotations

import FreeCAD

from coordasm_wb import bridge, env

MAX_MEMBERS = 6  # core.joints.members.MAX_MEMBERS; checked here before core is asked, for a clear message


def _member_color(obj):
    """The member's ShapeColor (RGB 0..1) when the GUI knows it, else None (core's palette)."""
    vo = getattr(obj, "ViewObject", None) if FreeCAD.GuiUp else None
    return tuple(float(c) for c in vo.ShapeColor[:3]) if vo is not None else None


def core_members(objects) -> list:
    """core.joints.Member for each document object: its solid, Label and colour."""
    joints = env.require_stage("core.joints", "joints from members")
    return [joints.Member(bridge.base_solid_of(o), o.Label, _member_color(o)) for o in objects]


def default_directions(objects) -> list[list[float]]:
    """The members' default directions (long axes pointing away from where the others meet), member order."""
    joints = env.require_stage("core.joints", "joints from members")
    return joints.joint_from_members(core_members(objects)).directions.tolist()


def design_joint(objects, directions, options: dict):
    """core's design of the members' joint with these directions (DesignResult); RuntimeError if none valid."""
    pipeline = env.require_stage("core.pipeline", "design pipeline")
    design = env.require_stage("core.joints.design", "joints from members")
    joints = env.require_stage("core.joints.members", "joints from members")
    members = core_members(objects)
    rows, joint = joints.kept_defaults(members, directions)  # rows kept at their defaults go as defaults:
    try:  # the record says they came from the members
        return design.design_members(members, rows, joint=joint, **options)
    except pipeline.DesignFailed as exc:
        raise RuntimeError(f"no valid design: {exc}") from exc


def make_joint(members, directions=None, **options):
    """Create the assembly of a joint and return it.

    members:    2-6 Part objects or PartDesign Bodies (one solid each) of one document.
    directions: one per member (App.Vector or (x, y, z); (0, 0, 0) holds that member), or None for the
                member axes.  Editable afterwards in the assembly's Directions.
    options:    make_assembly's (teeth_per_pair, seed, clearance, fillet, name, recompute).
    """
    from coordasm_wb.make.make_assembly import make_assembly, recompute_assembly, transaction

    members = list(members or [])
    if not 2 <= len(members) <= MAX_MEMBERS:
        raise ValueError(f"{len(members)} member(s) selected; a joint takes 2 to {MAX_MEMBERS} solids")
    docs = {m.Document.Name for m in members}
    if len(docs) != 1:
        raise ValueError("the members belong to different documents; put them in one document")
    recompute = options.pop("recompute", True)
    if directions is None:
        directions = default_directions(members)
    if len(directions) != len(members):
        raise ValueError(f"{len(directions)} directions for {len(members)} members; give one per member")
    doc = members[0].Document
    with transaction(doc, "Create joint"):
        obj = make_assembly(members[0], directions, name=options.pop("name", "Joint"), recompute=False, **options)
        obj.Base = None
        obj.Members = members
        for m in members:  # hidden, not deleted: the user can show them again
            m.Visibility = False
            if FreeCAD.GuiUp and m.ViewObject is not None:
                m.ViewObject.Visibility = False
        if recompute:
            recompute_assembly(obj)
    return obj
