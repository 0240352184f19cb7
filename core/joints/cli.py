"""The CLI's member path: `coordasm design a.step b.step c.step --out DIR` and `coordasm design joint_l`.

One member per file (label: the solid's name in the file, else the file stem; colour: the file's, if any),
or the members of a gallery joint by name.  Directions default to the member axes; --directions FILE gives
one per member (a zero row holds that member).
"""

from __future__ import annotations

import argparse
from typing import Any

from core.joints.gallery import GALLERY, names_gallery_joint
from core.joints.members import MAX_MEMBERS, MemberError


def wants_members(shapes: list[str]) -> bool:
    """Several SHAPE arguments, or one that names a gallery joint (a file of that name wins, as for shapes)."""
    return len(shapes) > 1 or names_gallery_joint(shapes[0])


def member_inputs(args: argparse.Namespace) -> tuple[list[Any], dict[str, Any]]:
    """(members for core.design, its direction keywords) from the parsed `design` arguments."""
    from core.io.directions import read_directions

    if args.preset or args.parts is not None:
        raise MemberError(
            "--preset and --parts do not apply to members: each member is one part (directions "
            "default to the member axes; give others with --directions FILE)"
        )
    shapes = list(args.shape)
    if len(shapes) > MAX_MEMBERS:
        raise MemberError(f"{len(shapes)} members given; a joint takes 2 to {MAX_MEMBERS} members (one file each)")
    if len(shapes) > 1:
        _no_builtin_among_files(shapes)
    members: list[Any] = GALLERY[shapes[0]]() if len(shapes) == 1 else shapes
    directions = None
    if args.directions:
        directions = read_directions(args.directions)
        if len(directions) != len(members):
            raise MemberError(
                f"the directions file {args.directions} has {len(directions)} directions for "
                f"{len(members)} members; give one per member"
            )
    return members, {"directions": directions}


def _no_builtin_among_files(shapes: list[str]) -> None:
    """A built-in name among member files (not a file of that name) is given alone: say so, not "file not found"."""
    from pathlib import Path

    from core.shapes import BUILTIN_SHAPES

    for s in shapes:
        if (s in GALLERY or s in BUILTIN_SHAPES) and not Path(s).exists():
            raise MemberError(
                f"{s} is a built-in shape, not a member file; give it alone (coordasm design {s} ...) or give "
                "2-6 member files"
            )
