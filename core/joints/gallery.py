"""The joint gallery: members of common timber and furniture joints (sizes in mm).

Each function returns the joint's MEMBERS (core.joints.Member, in part order); core.shapes registers the
union of each under the same name, so `coordasm design joint_l --out DIR` designs it with one part per
member.  Beams are 60 x 60 mm, 250-400 mm long (short enough for quick tests); boards are 18 mm thick.
Members overlap where they meet (a beam runs through the node), as a framer draws them before cutting.
"""

from __future__ import annotations

from typing import Callable

import build123d as bd

from core.joints.members import Member

S = 60.0  # beam section (mm)
BOARD = 18.0  # board thickness (mm)


def _box(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float) -> bd.Solid:
    """The axis-aligned box [x0, x1] x [y0, y1] x [z0, z1] (mm)."""
    return bd.Solid.make_box(x1 - x0, y1 - y0, z1 - z0).moved(bd.Location((x0, y0, z0)))


def _level_beam(angle_deg: float, length: float, z0: float = 0.0, section: float = S) -> bd.Solid:
    """A level square beam (section x section mm) from section/2 behind the z axis out `length` mm at
    `angle_deg` about z, bottom at z0."""
    return _box(-section / 2, -section / 2, z0, length, section / 2, z0 + section).rotate(bd.Axis.Z, angle_deg)


def joint_l() -> list[Member]:
    """A two-beam L corner (a frame corner): rails along +x and +y, lapped over the corner square."""
    return [Member(_box(0, 0, 0, 300, S, S), "rail x"), Member(_box(0, 0, 0, S, 300, S), "rail y")]


def joint_t() -> list[Member]:
    """A rail into a post (T): a 400 mm post, a rail entering its side 60 mm below its top."""
    post = _box(0, 0, 0, S, S, 400)
    rail = _box(0, 0, 280, 300, S, 280 + S)
    return [Member(rail, "rail"), Member(post, "post")]


def joint_splice() -> list[Member]:
    """A lap splice of two beams end to end along x, overlapping 90 mm.  Directions: the beams leave along
    -x and +x, the left one also rising at 45 degrees (a scarf: the cut between them is inclined, so each
    beam's end rests on the other's)."""
    left = _box(0, 0, 0, 250, S, S)
    right = _box(160, 0, 0, 410, S, S)
    return [Member(left, "beam left", direction=(-1.0, 0.0, 1.0)), Member(right, "beam right")]


def joint_corner() -> list[Member]:
    """A three-beam corner (a table-frame corner): beams along +x, +y, +z through the corner cube."""
    return [
        Member(_box(0, 0, 0, 300, S, S), "rail x"),
        Member(_box(0, 0, 0, S, 300, S), "rail y"),
        Member(_box(0, 0, 0, S, S, 300), "leg"),
    ]


POST = 120.0  # a held post's section (mm): a framer's post is wider than the beams it takes
BEAM = 80.0  # the beams of a held post (mm); mortises take 60 mm of the post, its walls keep 30 mm


def joint_post2() -> list[Member]:
    """A corner post with two beams: a 120 mm square post 300 mm tall held in place, 80 mm beams along +x and
    +y at mid height, 180 mm from the post's axis (a framer's proportions, as joint_post4_held).  The
    post has a cone cell, but core.joints.held_node houses the beams in it, so the interfaces lie on the
    members' faces."""
    post = _box(-POST / 2, -POST / 2, 0, POST / 2, POST / 2, 300)
    return [
        Member(post, "post", held=True),
        Member(_level_beam(0.0, 180, 110, BEAM), "beam x"),
        Member(_level_beam(90.0, 180, 110, BEAM), "beam y"),
    ]


def joint_post4_held() -> list[Member]:
    """A post held in place with four beams at one height (a timber-frame node): a 120 mm square post
    300 mm tall, 80 mm beams along +x, +y, -x, -y through it at mid height, 180 mm from the post's axis.
    The post's zero direction lies inside the hull of the beam directions: core.joints.held_node
    partitions it."""
    post = _box(-POST / 2, -POST / 2, 0, POST / 2, POST / 2, 300)
    beams = [
        Member(_level_beam(a, 180, 110, BEAM), f"beam {name}")
        for a, name in ((0.0, "+x"), (90.0, "+y"), (180.0, "-x"), (270.0, "-y"))
    ]
    return [Member(post, "post", held=True)] + beams


def joint_post4_two_heights() -> list[Member]:
    """joint_post4_held with its beams at two heights: the pair along +-x low (bottom 60 mm), the pair along
    +-y 90 degrees around and 1.5 sections (120 mm) higher."""
    post = _box(-POST / 2, -POST / 2, 0, POST / 2, POST / 2, 300)
    beams = [
        Member(_level_beam(a, 180, z0, BEAM), f"beam {name}")
        for a, z0, name in (
            (0.0, 60.0, "+x low"),
            (90.0, 60.0 + 1.5 * BEAM, "+y high"),
            (180.0, 60.0, "-x low"),
            (270.0, 60.0 + 1.5 * BEAM, "-y high"),
        )
    ]
    return [Member(post, "post", held=True)] + beams


def joint_cross4_flat() -> list[Member]:
    """A flat cross of four rails at one height (no post): rails along +x, +y, -x, -y, 180 mm from the
    centre, each running through the node.  Their cone graph is flexible: core.joints.flat_cross."""
    return [
        Member(_level_beam(a, 180, 0), f"rail {name}")
        for a, name in ((0.0, "+x"), (90.0, "+y"), (180.0, "-x"), (270.0, "-y"))
    ]


def joint_node4() -> list[Member]:
    """A four-beam space node: 250 mm beams along the tetrahedral directions through a common centre."""
    dirs = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
    out = []
    for k, d in enumerate(dirs):
        v = bd.Vector(*d).normalized()
        helper = bd.Vector(0, 0, 1) if abs(v.Z) < 0.9 else bd.Vector(1, 0, 0)
        box = _box(-S / 2, -S / 2, -S / 2, 250, S / 2, S / 2)
        out.append(
            Member(box.moved(bd.Location(bd.Plane(origin=(0, 0, 0), x_dir=v, z_dir=v.cross(helper)))), f"strut {k + 1}")
        )
    return out


def joint_post120() -> list[Member]:
    """Two beams meeting at 120 degrees on top of a 300 mm post (a pergola corner)."""
    post = _box(-S / 2, -S / 2, -300, S / 2, S / 2, 0)
    a = _level_beam(0.0, 300)
    b = _level_beam(120.0, 300)
    return [Member(a, "beam 0"), Member(b, "beam 120"), Member(post, "post")]


def joint_cabinet() -> list[Member]:
    """The corner of a cabinet carcass: an 18 mm side (300 deep, 400 high), a top on it (400 x 300) and a
    back over both (400 x 418)."""
    side = _box(0, 0, 0, BOARD, 300, 400)
    top = _box(0, 0, 400, 400, 300, 400 + BOARD)
    back = _box(0, 300, 0, 400, 300 + BOARD, 400 + BOARD)
    return [Member(side, "side"), Member(top, "top"), Member(back, "back")]


GALLERY: dict[str, Callable[[], list[Member]]] = {
    "joint_l": joint_l,
    "joint_t": joint_t,
    "joint_splice": joint_splice,
    "joint_corner": joint_corner,
    "joint_post2": joint_post2,
    "joint_post4_held": joint_post4_held,
    "joint_post4_two_heights": joint_post4_two_heights,
    "joint_cross4_flat": joint_cross4_flat,
    "joint_node4": joint_node4,
    "joint_post120": joint_post120,
    "joint_cabinet": joint_cabinet,
}


def names_gallery_joint(shape) -> bool:
    """`shape` is a gallery joint's name (a file of that name wins, as for built-in shapes)."""
    from pathlib import Path

    return isinstance(shape, str) and shape in GALLERY and not Path(shape).is_file()
