"""Hand-built test assemblies for the verifier (build123d, millimetres).

Every builder returns `Built(solids, directions, expected)`:

* solids:     list of labelled build123d Solids, in part order (the last part is the fixed one);
* directions: (K, 3) requested disassembly directions, or None;
* expected:   the facts the verifier must report, keyed like `verify --json`
              (unique_coordinate_motion, unique, coordinate, dof, matches_directions) plus
              "unsupported" (bool: touching curved faces must be reported).

The "teeth" assemblies follow docs/design.md section 4.2 ("Interface model") by hand: cones F_i around C
from plane splits, rectangular prism teeth on the cone planes Pi_ij swept into the neighbour (side walls contain
n_ij, so they slide under t_i - t_j), G_i = (F_i + own teeth) - neighbours' teeth, part = shape & G_i.

Why the key variants lose uniqueness (pair locks: with one tooth, the relative motion of i and j is
restricted to translation along n_ij, i.e. t_i - t_j up to scale):
* three parts (coplanar directions): pairs (0,2) and (1,2) alone leave Y_0 - Y_1 free in the
  directions' plane (two parameters); the single tooth of pair (0,1) is the key that couples them.
  Extending that tooth radially through the outer face removes its outer end wall, which frees
  sliding along the tooth (a direction inside the directions' plane): not unique either.
* four parts (tetrahedral directions): teeth on (0,3), (1,3), (2,3) give Y_i = a_i (t_i - t_3);
  the tooth of (0,1) forces a_0 = a_1 and the single tooth of (1,2) forces a_1 = a_2.  Pair (0,2)
  has no tooth (it would be redundant).  Without the (1,2) tooth a_2 is free: not unique.  That
  tooth's axis is (t_1 - t_2) x t_0, the direction of its plane inside span(t_1 - t_3, t_2 - t_3);
  run out through the cube's face it loses its end wall and the parts can slide along it.
"""

from __future__ import annotations

from typing import NamedTuple

import build123d as bd
import numpy as np

from core.model.cones import ConePartition, boundary_arc, cone_partition
from core.model.interface import PairInterface, Tooth


class Built(NamedTuple):
    solids: list[bd.Solid]
    directions: np.ndarray | None
    expected: dict


# ----------------------------------------------------------------------------------------- helpers


def box(lo, hi) -> bd.Solid:
    """Axis-aligned box between corners lo and hi (mm)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    size = hi - lo
    return bd.Solid.make_box(*size, bd.Plane(origin=tuple(lo)))


def one_solid(shape, what: str) -> bd.Solid:
    solids = shape.solids() if not isinstance(shape, bd.Solid) else [shape]
    solids = [s for s in solids if s.volume > 1e-9]
    if len(solids) != 1:
        raise RuntimeError(f"{what}: expected one solid, got {len(solids)}")
    return solids[0]


def labelled(solids: list, names: list[str] | None = None) -> list[bd.Solid]:
    out = []
    for k, s in enumerate(solids):
        s = one_solid(s, f"part {k + 1}")
        s.label = names[k] if names else f"P{k + 1}"
        out.append(s)
    return out


def transformed(built: Built, scale: float = 1.0, rotation=None, translation=(0.0, 0.0, 0.0)) -> Built:
    """The same assembly after x -> scale * R x + translation (directions rotated with it)."""
    rot = np.eye(3) if rotation is None else np.asarray(rotation, float)
    m = np.eye(4)
    m[:3, :3] = scale * rot
    m[:3, 3] = translation
    from OCP.gp import gp_GTrsf, gp_Mat, gp_XYZ
    from OCP.BRepBuilderAPI import BRepBuilderAPI_GTransform, BRepBuilderAPI_Transform
    from OCP.gp import gp_Trsf

    out = []
    for s in built.solids:
        if np.allclose(rot @ rot.T, np.eye(3)) and scale > 0:
            # a similarity: exact transform (keeps analytic planes and cylinders)
            t = gp_Trsf()
            t.SetValues(*m[0], *m[1], *m[2])
            shape = BRepBuilderAPI_Transform(s.wrapped, t, True).Shape()
        else:
            g = gp_GTrsf(gp_Mat(*m[:3, :3].ravel()), gp_XYZ(*m[:3, 3]))
            shape = BRepBuilderAPI_GTransform(s.wrapped, g, True).Shape()
        new = bd.Solid(shape)
        new.label = s.label
        out.append(new)
    dirs = None if built.directions is None else np.asarray(built.directions) @ rot.T
    return Built(out, dirs, built.expected)


def random_rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _halfspace(center: np.ndarray, normal: np.ndarray, size: float) -> bd.Solid:
    """{x : normal . (x - center) >= 0} inside a cube of side ~4 size around center."""
    n = normal / np.linalg.norm(normal)
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    x = np.cross(n, helper)
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    origin = center - 2 * size * x - 2 * size * y
    return bd.Solid.make_box(
        4 * size, 4 * size, 2 * size, bd.Plane(origin=tuple(origin), x_dir=tuple(x), z_dir=tuple(n))
    )


def tooth_prism(pair: PairInterface, tooth: Tooth) -> bd.Solid:
    """The tooth as a box solid (corners = PairInterface.tooth_vertices)."""
    n = pair.normal
    sweep = -n if tooth.owner == pair.i else n
    u = tooth.axis_u
    y = np.cross(sweep, u)
    origin = tooth.center - tooth.half_u * u - tooth.half_v * y
    return bd.Solid.make_box(
        2 * tooth.half_u,
        2 * tooth.half_v,
        tooth.depth,
        bd.Plane(origin=tuple(origin), x_dir=tuple(u), z_dir=tuple(sweep)),
    )


def place_tooth(
    part: ConePartition,
    i: int,
    j: int,
    radius: float,
    offset: float = 0.0,
    angle_deg: float = 0.0,
    half_u: float = 5.0,
    half_v: float = 4.0,
    depth: float = 4.0,
    owner: int | None = None,
) -> Tooth:
    """A tooth on the cone face between parts i < j.

    Its centre is at distance `radius` from C along the middle of the face's wedge, moved by
    `offset` across it; axis_u is the wedge middle turned in-plane by angle_deg.
    """
    u, v, phi0, phi1 = boundary_arc(part, i, j)
    phi = 0.5 * (phi0 + phi1)
    m = np.cos(phi) * u + np.sin(phi) * v
    w = np.cross(part.pair_normal(i, j), m)
    a = np.radians(angle_deg)
    axis = np.cos(a) * m + np.sin(a) * w
    return Tooth(part.center + radius * m + offset * w, axis, half_u, half_v, depth, i if owner is None else owner)


def teeth_parts(
    directions, shape: bd.Solid, teeth: dict[tuple[int, int], list[Tooth]], center=(0.0, 0.0, 0.0)
) -> list[bd.Solid]:
    """Parts shape & G_i of the teeth construction (checks the medial-slab rule and the tiling)."""
    part = cone_partition(directions, center)
    c = part.center
    bb = shape.bounding_box()
    size = 2.0 * (np.linalg.norm(np.array(tuple(bb.max)) - c) + np.linalg.norm(np.array(tuple(bb.min)) - c))
    regions = []
    for i in range(part.n_parts):
        g = None
        for k in range(part.n_parts):
            if k == i:
                continue
            h = _halfspace(c, part.directions[i] - part.directions[k], size)
            g = h if g is None else one_solid(g & h, f"cone {i + 1}")
        regions.append(g)
    own: dict[int, list[bd.Solid]] = {i: [] for i in range(part.n_parts)}
    taken: dict[int, list[bd.Solid]] = {i: [] for i in range(part.n_parts)}
    for (i, j), lst in teeth.items():
        if (i, j) not in part.pairs:
            raise ValueError(f"parts {i} and {j} are not neighbours")
        pair = PairInterface(i, j, part.pair_normal(i, j), lst)
        for tooth in lst:
            other = j if tooth.owner == i else i
            verts = pair.tooth_vertices(tooth)
            if not part.in_half_slab(other, tooth.owner, verts, tol=1e-9 * size).all():
                raise ValueError(f"a tooth of pair ({i}, {j}) leaves the medial slab; make it smaller")
            prism = tooth_prism(pair, tooth)
            own[tooth.owner].append(prism)
            taken[other].append(prism)
    parts = []
    for i, g in enumerate(regions):
        for p in own[i]:
            g = one_solid(g + p, f"region {i + 1} with its teeth")
        for p in taken[i]:
            g = one_solid(g - p, f"region {i + 1} without its neighbours' teeth")
        parts.append(one_solid(shape & g, f"part {i + 1}"))
    total = sum(p.volume for p in parts)
    if abs(total - shape.volume) > 1e-6 * shape.volume:
        raise RuntimeError(f"parts do not tile the shape: volume {total} vs {shape.volume}")
    return parts


def tetra_directions() -> np.ndarray:
    return np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3.0)


def planar3_directions() -> np.ndarray:
    a = 2 * np.pi * np.arange(3) / 3
    return np.column_stack([np.cos(a), np.sin(a), np.zeros(3)])


UNIQUE = {
    "unique_coordinate_motion": True,
    "unique": True,
    "coordinate": True,
    "dof": 1,
    "matches_directions": True,
    "unsupported": False,
}
NOT_UNIQUE = {"unique_coordinate_motion": False, "unique": False, "unsupported": False}


# --------------------------------------------------------------------------------------- assemblies


def example_3_4() -> Built:
    """3D version of a three-part slide-apart example: parts 1 and 2 leave a fixed base together.

    Directions (relative to the base): part 1 along +x, part 2 along +y.  Cone planes are x = 0
    (part 1 / base), y = 0 (part 2 / base) and x = y (parts 1 / 2): an axis-aligned quadrant base
    and two 45-degree wedges, each pair joined by one rectangular tooth.
    """
    dirs = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
    shape = box((-30, -30, -15), (30, 30, 15))
    part = cone_partition(dirs, (0, 0, 0))
    teeth = {
        (0, 1): [place_tooth(part, 0, 1, 18.0, 0.0, 0.0, 5.0, 4.0, 4.0, owner=0)],
        (0, 2): [place_tooth(part, 0, 2, 16.0, 3.0, 20.0, 5.0, 4.0, 4.0, owner=2)],
        (1, 2): [place_tooth(part, 1, 2, 16.0, -3.0, -15.0, 5.0, 4.0, 4.0, owner=1)],
    }
    return Built(labelled(teeth_parts(dirs, shape, teeth), ["wedge_x", "wedge_y", "base"]), dirs, dict(UNIQUE))


def _three_part_teeth(key: str = "full") -> dict[tuple[int, int], list[Tooth]]:
    part = cone_partition(planar3_directions(), (0, 0, 0))
    if key == "open":  # the key tooth reaches through the outer face: its outer end wall is gone
        key_teeth = [place_tooth(part, 0, 1, 32.0, 0.0, 0.0, 20.0, 4.0, 4.0, owner=0)]
    elif key == "removed":
        key_teeth = []
    else:
        key_teeth = [place_tooth(part, 0, 1, 22.0, 0.0, 0.0, 6.0, 4.0, 4.0, owner=0)]
    return {
        (0, 1): key_teeth,
        (0, 2): [
            place_tooth(part, 0, 2, 14.0, 8.0, 25.0, 5.0, 3.5, 4.0, owner=0),
            place_tooth(part, 0, 2, 28.0, -8.0, -20.0, 5.0, 3.5, 4.0, owner=2),
        ],
        (1, 2): [
            place_tooth(part, 1, 2, 14.0, -8.0, 15.0, 5.0, 3.5, 4.0, owner=2),
            place_tooth(part, 1, 2, 28.0, 8.0, -30.0, 5.0, 3.5, 4.0, owner=1),
        ],
    }


def three_part_sphere() -> Built:
    """The three-part teeth assembly cut from a sphere of radius 45: curved outer faces that
    meet only along edges (no curved contact), and the same unique coordinate motion."""
    dirs = planar3_directions()
    parts = teeth_parts(dirs, bd.Solid.make_sphere(45.0), _three_part_teeth("full"))
    return Built(labelled(parts), dirs, dict(UNIQUE))


def three_part(key: str = "full") -> Built:
    """Box 80 x 80 x 50 cut into three wedges (directions 120 degrees apart in the xy plane).

    key="full": unique coordinate motion.  key="removed": the single tooth between parts 1 and 2
    is gone; key="open": that tooth runs out through the outer face, losing its outer end wall.
    Both variants are not unique.
    """
    dirs = planar3_directions()
    shape = box((-40, -40, -25), (40, 40, 25))
    parts = teeth_parts(dirs, shape, _three_part_teeth(key))
    expected = dict(UNIQUE) if key == "full" else dict(NOT_UNIQUE)
    return Built(labelled(parts), dirs, expected)


def four_part(key: str = "full") -> Built:
    """Cube of side 80 cut into four cones (tetrahedral directions), teeth on five of the six pairs.

    The single tooth of pair (parts 2, 3) is the key; its long axis runs along
    (t_1 - t_2) x t_0, the one direction in its plane that the other pairs' locks leave free.
    key="removed" drops it; key="open" lengthens it so that it runs out through the cube's face,
    losing its outer end wall (sliding out along its axis becomes possible).  Both: not unique.
    """
    dirs = tetra_directions()
    shape = box((-40, -40, -40), (40, 40, 40))
    part = cone_partition(dirs, (0, 0, 0))
    u, v, phi0, phi1 = boundary_arc(part, 1, 2)
    mid = 0.5 * (phi0 + phi1)
    m = np.cos(mid) * u + np.sin(mid) * v
    axis = -np.cross(dirs[1] - dirs[2], dirs[0])
    axis /= np.linalg.norm(axis)
    if key == "open":
        key_teeth = [Tooth(22.0 * m + 18.0 * axis, axis, 26.0, 4.0, 4.0, 1)]
    elif key == "removed":
        key_teeth = []
    else:
        key_teeth = [Tooth(22.0 * m, axis, 8.0, 4.0, 4.0, 1)]
    teeth = {
        (0, 3): [place_tooth(part, 0, 3, 22.0, 4.0, 20.0, 5.0, 4.0, 4.0, owner=0)],
        (1, 3): [place_tooth(part, 1, 3, 22.0, -4.0, -25.0, 5.0, 4.0, 4.0, owner=3)],
        (2, 3): [place_tooth(part, 2, 3, 22.0, 3.0, 30.0, 5.0, 4.0, 4.0, owner=2)],
        (0, 1): [place_tooth(part, 0, 1, 22.0, -3.0, 15.0, 5.0, 4.0, 4.0, owner=1)],
        (1, 2): key_teeth,
    }
    parts = teeth_parts(dirs, shape, teeth)
    return Built(labelled(parts), dirs, dict(UNIQUE) if key == "full" else dict(NOT_UNIQUE))


def box_cut_by_plane() -> Built:
    """A box cut in two by one plane: the halves can move apart in every opening way (DOF 6)."""
    a = box((-30, -20, -15), (0, 20, 15))
    b = box((0, -20, -15), (30, 20, 15))
    return Built(
        labelled([a, b]), None, {"unique_coordinate_motion": False, "unique": False, "dof": 6, "unsupported": False}
    )


def square_peg() -> Built:
    """A square peg in a blind square hole: the only motion is pulling it out (2 parts: coordinate)."""
    block = box((-20, -20, 0), (20, 20, 30)) - box((-8, -8, 15), (8, 8, 30))
    peg = box((-8, -8, 15), (8, 8, 40))
    return Built(labelled([peg, block], ["peg", "block"]), np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 1.0]]), dict(UNIQUE))


def round_peg() -> Built:
    """A round peg in a blind round hole: the side contact is curved (reported unsupported) and the
    peg could also turn, so the verdict is no."""
    block = box((-20, -20, 0), (20, 20, 30)) - bd.Solid.make_cylinder(8, 15, bd.Plane(origin=(0, 0, 15)))
    peg = bd.Solid.make_cylinder(8, 25, bd.Plane(origin=(0, 0, 15)))
    return Built(
        labelled([peg, block], ["peg", "block"]),
        None,
        {"unique_coordinate_motion": False, "unique": False, "unsupported": True},
    )


def blocked_direction() -> Built:
    """The square peg, with the request that the peg leave sideways (+x): the true motion is +z."""
    built = square_peg()
    dirs = np.array([[1.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    return Built(
        built.solids,
        dirs,
        {
            "unique_coordinate_motion": False,
            "unique": True,
            "coordinate": True,
            "matches_directions": False,
            "dof": 1,
            "unsupported": False,
        },
    )


def sequential() -> Built:
    """Telescoping pegs: the middle peg leaves the base, and the inner peg leaves the middle one,
    one after the other or together at any rates: two DOF, not unique."""
    base = box((-20, -20, 0), (20, 20, 30)) - box((-10, -10, 10), (10, 10, 30))
    middle = box((-10, -10, 10), (10, 10, 40)) - box((-5, -5, 25), (5, 5, 40))
    inner = box((-5, -5, 25), (5, 5, 50))
    return Built(
        labelled([inner, middle, base], ["inner", "middle", "base"]),
        None,
        {"unique_coordinate_motion": False, "unique": False, "dof": 2, "unsupported": False},
    )


def one_part_moves() -> Built:
    """A peg in an L-shaped cavity holds a block in the cavity's tunnel: the peg must leave first,
    alone.  The motion is unique but not coordinate (block and base have the same twist)."""
    base = (box((-20, -20, -10), (40, 20, 40)) - box((-8, -8, 0), (8, 8, 40))) - box((8, -8, 0), (28, 8, 16))
    peg = box((-8, -8, 0), (8, 8, 50))
    block = box((8, -8, 0), (28, 8, 16))
    return Built(
        labelled([peg, block, base], ["peg", "block", "base"]),
        None,
        {"unique_coordinate_motion": False, "unique": True, "coordinate": False, "dof": 1, "unsupported": False},
    )


ALL = {
    "example_3_4": example_3_4,
    "three_part": lambda: three_part("full"),
    "three_part_sphere": three_part_sphere,
    "three_part_key_removed": lambda: three_part("removed"),
    "three_part_open_slot": lambda: three_part("open"),
    "four_part": lambda: four_part("full"),
    "four_part_key_removed": lambda: four_part("removed"),
    "four_part_open_slot": lambda: four_part("open"),
    "box_cut_by_plane": box_cut_by_plane,
    "square_peg": square_peg,
    "round_peg": round_peg,
    "blocked_direction": blocked_direction,
    "sequential": sequential,
    "one_part_moves": one_part_moves,
}
