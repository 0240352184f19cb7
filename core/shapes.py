"""Built-in analytic shapes for examples, tests and benchmarks (sizes in millimetres).

Each builder returns one build123d Solid centred near the origin (its bulk around the origin, so a
reference sphere fits there).  `builtin_shape(name)`
looks one up by the name the CLI accepts.  The gallery joints (core.joints.gallery: joint_l, joint_t, ...)
are registered as the union of their members; `coordasm design joint_l` designs them member by member.
"""

from __future__ import annotations

import math
from typing import Callable

import build123d as bd

from core.joints.gallery import GALLERY
from core.joints.members import joint_from_members


def sphere(radius: float = 50.0) -> bd.Solid:
    return bd.Solid.make_sphere(radius)


def torus(major: float = 50.0, minor: float = 22.0) -> bd.Solid:
    return bd.Solid.make_torus(major, minor)


def bowl(radius: float = 60.0, wall: float = 12.0, cut_height: float = 20.0) -> bd.Solid:
    """A dog bowl: a hollow hemisphere-like cup with a flat base and a thick rim."""
    outer = bd.Solid.make_sphere(radius)
    inner = bd.Solid.make_sphere(radius - wall).moved(bd.Location((0, 0, cut_height * 0.5)))
    keep = bd.Solid.make_box(4 * radius, 4 * radius, radius + cut_height, bd.Plane.XY.offset(-radius * 0.8))
    keep = keep.moved(bd.Location((-2 * radius, -2 * radius, 0)))
    cup = (outer - inner) & keep
    return _single_solid(cup, "bowl")


def mug(
    radius: float = 40.0,
    wall: float = 5.5,
    height: float = 90.0,
    bottom: float = 6.0,
    handle_radius: float = 24.0,
    handle_thickness: float = 12.0,
) -> bd.Solid:
    """A thin-walled mug with a handle (centred on the origin, axis z): a cup of outer `radius`,
    side `wall` and base `bottom` thick, and a half-torus handle of tube diameter `handle_thickness`
    in the xz plane on the +x side.  Its walls are a little thicker than tau (2 % of the diagonal,
    3.2 mm), so cuts that graze them leave thin material (issue 10: fins on the handle part)."""
    z0 = -height / 2
    outer = bd.Solid.make_cylinder(radius, height).moved(bd.Location((0, 0, z0)))
    cavity = bd.Solid.make_cylinder(radius - wall, height).moved(bd.Location((0, 0, z0 + bottom)))
    ring = bd.Solid.make_torus(handle_radius, handle_thickness / 2).moved(
        bd.Location((radius - wall / 2, 0, 0), (1, 0, 0), 90)
    )
    keep = bd.Solid.make_box(2 * handle_radius, 4 * handle_radius, 4 * handle_radius).moved(
        bd.Location((radius - wall / 2, -2 * handle_radius, -2 * handle_radius))
    )
    return _single_solid((outer + (ring & keep)) - cavity, "mug")


def box(x: float = 80.0, y: float = 60.0, z: float = 50.0) -> bd.Solid:
    return bd.Solid.make_box(x, y, z).moved(bd.Location((-x / 2, -y / 2, -z / 2)))


def double_torus(major: float = 28.0, minor: float = 11.0, spacing: float = 60.0) -> bd.Solid:
    """Genus 2: two tori side by side along x, fused where their tubes overlap at the origin."""
    if spacing >= 2 * (major + minor) or spacing <= 2 * (major - minor):
        raise ValueError("double_torus: spacing must make the two tubes overlap without closing the holes")
    left = bd.Solid.make_torus(major, minor).moved(bd.Location((-spacing / 2, 0, 0)))
    right = bd.Solid.make_torus(major, minor).moved(bd.Location((spacing / 2, 0, 0)))
    return _single_solid(left + right, "double_torus")


def genus4(
    radius: float = 60.0, thickness: float = 32.0, hole: float = 11.0, hole_offset: float = 26.0, rounding: float = 8.0
) -> bd.Solid:
    """Genus 4 (a stand-in for FERTILITY): a thick rounded disc with four through holes in a 2 x 2 grid.

    The centre stays solid (material within hole_offset*sqrt(2) - hole of the axis) so a reference
    sphere fits there.
    """
    disc = bd.Solid.make_cylinder(radius, thickness).moved(bd.Location((0, 0, -thickness / 2)))
    disc = disc.fillet(rounding, disc.edges())
    for sx in (-1, 1):
        for sy in (-1, 1):
            drill = bd.Solid.make_cylinder(hole, 2 * thickness).moved(
                bd.Location((sx * hole_offset, sy * hole_offset, -thickness))
            )
            disc = disc - drill
    return _single_solid(disc, "genus4")


def vase(height: float = 110.0, well_radius: float = 11.0, well_depth: float = 55.0) -> bd.Solid:
    """A vase of revolution about z (spline profile, flat foot and lip) with a well from the top."""
    h = height / 110.0  # profile drawn for 110 mm, scaled
    prof = [(30 * h, 0.0), (40 * h, 25 * h), (29 * h, 68 * h), (18 * h, 95 * h), (24 * h, 110 * h)]
    base_z = -0.42 * height  # puts the belly (widest part, where the reference sphere goes) near z = 0
    pts = [bd.Vector(x, 0, z + base_z) for x, z in prof]
    side = bd.Edge.make_spline(pts)
    wire = bd.Wire(
        [
            bd.Edge.make_line((0, 0, base_z), pts[0]),
            side,
            bd.Edge.make_line(pts[-1], (0, 0, height + base_z)),
            bd.Edge.make_line((0, 0, height + base_z), (0, 0, base_z)),
        ]
    )
    body = bd.Solid.revolve(bd.Face(wire), 360, bd.Axis.Z)
    well = bd.Solid.make_cylinder(well_radius, well_depth + 1.0).moved(
        bd.Location((0, 0, height + base_z - well_depth))
    )
    return _single_solid(body - well, "vase")


def house(width: float = 80.0, depth: float = 60.0, wall_height: float = 50.0, roof_height: float = 35.0) -> bd.Solid:
    """A house: box body, gable roof (triangular prism, ridge along y) and a chimney."""
    z0 = -0.6 * wall_height
    body = bd.Solid.make_box(width, depth, wall_height).moved(bd.Location((-width / 2, -depth / 2, z0)))
    top = z0 + wall_height
    tri = bd.Face(
        bd.Wire.make_polygon([(-width / 2, 0, top), (width / 2, 0, top), (0, 0, top + roof_height)], close=True)
    )
    roof = bd.Solid.extrude(tri, (0, depth, 0)).moved(bd.Location((0, -depth / 2, 0)))
    cw = 0.15 * width
    chimney = bd.Solid.make_box(cw, cw, roof_height).moved(
        bd.Location((0.25 * width - cw / 2, -cw / 2, top + 0.3 * roof_height))
    )
    return _single_solid(body + roof + chimney, "house")


def teddy(scale: float = 1.0) -> bd.Solid:
    """A teddy-like figure from fused spheres: body, head, ears, snout, arms, legs (about 80 x 50 x 120 mm)."""
    balls = [
        ((0, 0, 0), 30),
        ((0, 0, 42), 20),
        ((-15, 0, 58), 8),
        ((15, 0, 58), 8),
        ((0, -17, 38), 8),
        ((-28, -4, 12), 11),
        ((28, -4, 12), 11),
        ((-18, -10, -24), 13),
        ((18, -10, -24), 13),
    ]
    shape = None
    for (x, y, z), r in balls:
        ball = bd.Solid.make_sphere(r * scale).moved(bd.Location((x * scale, y * scale, z * scale)))
        shape = ball if shape is None else shape + ball
    return _single_solid(shape, "teddy")


def pumpkin(lobes: int = 8, lobe_radius: float = 36.0, lobe_offset: float = 16.0) -> bd.Solid:
    """A pumpkin: `lobes` spheres arranged around z (their seams make the ribs) and a stem."""
    if lobes < 3:
        raise ValueError("pumpkin needs at least 3 lobes")
    shape = None
    for k in range(lobes):
        a = 2 * math.pi * k / lobes
        ball = bd.Solid.make_sphere(lobe_radius).moved(
            bd.Location((lobe_offset * math.cos(a), lobe_offset * math.sin(a), 0))
        )
        shape = ball if shape is None else shape + ball
    top = math.sqrt(lobe_radius**2 - lobe_offset**2)
    stem = bd.Solid.make_cylinder(0.14 * lobe_radius, 0.6 * lobe_radius).moved(bd.Location((0, 0, top - 6.0)))
    return _single_solid(shape + stem, "pumpkin")


def _beam(direction, section: float, length: float) -> bd.Solid:
    """A square beam of side `section` from just behind the node (−section/2) out to `length` along direction."""
    d = bd.Vector(*direction).normalized()
    helper = bd.Vector(0, 0, 1) if abs(d.Z) < 0.9 else bd.Vector(1, 0, 0)
    z_dir = d.cross(helper).normalized()
    box = bd.Solid.make_box(length + section / 2, section, section).moved(
        bd.Location((-section / 2, -section / 2, -section / 2))
    )
    return box.moved(bd.Location(bd.Plane(origin=(0, 0, 0), x_dir=d, z_dir=z_dir)))


def _beam_node(name: str, directions, section: float, length: float) -> bd.Solid:
    shape = None
    for d in directions:
        beam = _beam(d, section, length)
        shape = beam if shape is None else shape + beam
    return _single_solid(shape, name)


_CORNER3 = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
_CROSS4 = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)]
_TETRA4 = [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)]
_POST4 = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)]


def joint_corner3(section: float = 30.0, length: float = 90.0) -> bd.Solid:
    """Furniture corner: three square beams along +x, +y, +z meeting at a node (a table-leg corner)."""
    return _beam_node("joint_corner3", _CORNER3, section, length)


def joint_cross4(section: float = 30.0, length: float = 90.0) -> bd.Solid:
    """Cross halving node: four square beams in the xy plane along +x, +y, -x, -y.

    With each beam moving out along its own axis this one cannot have a unique coordinate motion:
    the four directions form a square, so the contact graph is flexible (opposite beams can move
    out as two rigid halves).  Kept as the negative example of the benchmark.
    """
    return _beam_node("joint_cross4", _CROSS4, section, length)


def joint_post4(section: float = 30.0, length: float = 90.0) -> bd.Solid:
    """Post-and-beam corner: a post through the node (up and down, split there) and two beams along +x, +y."""
    return _beam_node("joint_post4", _POST4, section, length)


def joint_tetra4(section: float = 30.0, length: float = 90.0) -> bd.Solid:
    """Space-frame node: four square beams along the tetrahedral directions."""
    return _beam_node("joint_tetra4", _TETRA4, section, length)


# ----------------------------------------------------------------------------------- reference assemblies


def _half_space(normal, size: float = 1000.0) -> bd.Solid:
    """A big box filling {x : normal . x >= 0} within `size` of the origin."""
    n = bd.Vector(*normal).normalized()
    helper = bd.Vector(0, 0, 1) if abs(n.Z) < 0.9 else bd.Vector(1, 0, 0)
    x_dir = helper.cross(n).normalized()
    y_dir = n.cross(x_dir)
    origin = -x_dir * (size / 2) - y_dir * (size / 2)
    return bd.Solid.make_box(size, size, size / 2, bd.Plane(origin=origin, x_dir=x_dir, z_dir=n))


def mortise_tenon_bowl(
    parts: int = 3,
    tenon_radius: float = 54.0,
    tenon_width: float = 5.0,
    tenon_z: tuple[float, float] = (-5.0, 9.0),
    tenon_depth: float = 15.0,
    shape: bd.Solid | None = None,
) -> tuple[list[bd.Solid], list[tuple[float, float, float]]]:
    """The dog bowl cut the traditional way (the paper's Fig. 13 comparison): `parts` equal sectors
    about z, each neighbouring pair joined by one mortise-and-tenon joint, each part moving out
    radially (directions in the xy plane, 360/parts degrees apart; sector k is centred on direction k).

    Sector i = bowl ∩ {x : (a_i - a_j) . x >= 0 for all j}.  The joint between neighbours i < j is a
    rectangular tenon owned by part i: it sits in the bowl wall on the shared cut plane (radial
    centre `tenon_radius`, radial width `tenon_width`, heights `tenon_z`), and reaches `tenon_depth`
    into part j's side along n_ij = (a_i - a_j)/|a_i - a_j|, the direction part i moves relative to
    part j, so its four side walls slide and its end cap separates.  Returns (parts, directions),
    sizes in mm.
    """
    if parts < 3:
        raise ValueError("mortise_tenon_bowl needs at least 3 parts (sectors of at most 120 degrees)")
    cup = bowl() if shape is None else shape
    ang = [2 * math.pi * k / parts for k in range(parts)]
    dirs = [(math.cos(a), math.sin(a), 0.0) for a in ang]
    sectors = []
    for i in range(parts):
        piece = cup
        for j in range(parts):
            if j != i:
                piece = piece & _half_space(tuple(bd.Vector(*dirs[i]) - bd.Vector(*dirs[j])))
        sectors.append(piece)
    z0, z1 = tenon_z
    for i in range(parts):
        j = (i + 1) % parts
        a, b = bd.Vector(*dirs[i]), bd.Vector(*dirs[j])
        n = (a - b).normalized()  # part i moves along +n relative to part j; j's side is n . x < 0
        radial = (a + b).normalized()  # the shared cut half-plane runs along the bisector
        y_dir = n.cross(radial)  # vertical: +z or -z depending on the pair's orientation
        base_z = z0 if y_dir.Z > 0 else z1
        corner = radial * (tenon_radius - tenon_width / 2) + bd.Vector(0, 0, base_z) - n * tenon_depth
        # box: radial [r - w/2, r + w/2], heights [z0, z1], along n from -depth to 0 (inside part j's side)
        tenon = bd.Solid.make_box(tenon_width, z1 - z0, tenon_depth, bd.Plane(origin=corner, x_dir=radial, z_dir=n))
        tenon = tenon & cup
        sectors[i] = sectors[i] + tenon
        sectors[j] = sectors[j] - tenon
    out = []
    for k, piece in enumerate(sectors):
        out.append(_single_solid(piece, f"mortise_tenon_bowl part {k + 1}"))
    return out, dirs


def _single_solid(shape, name: str) -> bd.Solid:
    solids = shape.solids()
    if len(solids) != 1:
        raise RuntimeError(f"built-in shape {name!r} came out as {len(solids)} solids")
    return solids[0]


BUILTIN_SHAPES: dict[str, Callable[[], bd.Solid]] = {
    "sphere": sphere,
    "torus": torus,
    "bowl": bowl,
    "box": box,
    "mug": mug,
    "double_torus": double_torus,
    "genus4": genus4,
    "vase": vase,
    "house": house,
    "teddy": teddy,
    "pumpkin": pumpkin,
    "joint_corner3": joint_corner3,
    "joint_cross4": joint_cross4,
    "joint_post4": joint_post4,
    "joint_tetra4": joint_tetra4,
}

# Natural disassembly directions of shapes that have them (joints: every beam moves out along its axis).
BUILTIN_DIRECTIONS: dict[str, list[tuple[float, float, float]]] = {
    "joint_corner3": _CORNER3,
    "joint_cross4": _CROSS4,
    "joint_post4": _POST4,
    "joint_tetra4": _TETRA4,
}


def _gallery_union(name: str) -> Callable[[], bd.Solid]:
    """The union of a gallery joint's members (core.joints.gallery) as a built-in shape."""

    def build() -> bd.Solid:
        return joint_from_members(GALLERY[name]()).shape

    build.__doc__ = f"The union of the members of the gallery joint {name!r} (core.joints.gallery)."
    return build


BUILTIN_SHAPES.update({name: _gallery_union(name) for name in GALLERY})

# Genus of each built-in shape (number of handles), for tests and the benchmark table.
BUILTIN_GENUS: dict[str, int] = {name: 0 for name in BUILTIN_SHAPES}
BUILTIN_GENUS.update({"torus": 1, "double_torus": 2, "genus4": 4})


def builtin_shape(name: str) -> bd.Solid:
    try:
        return BUILTIN_SHAPES[name]()
    except KeyError:
        raise KeyError(f"unknown built-in shape {name!r}; choose one of: {', '.join(sorted(BUILTIN_SHAPES))}") from None


def builtin_directions(name: str) -> list[tuple[float, float, float]] | None:
    """The shape's own disassembly directions (unit not required), or None if it has none."""
    if name not in BUILTIN_SHAPES:
        raise KeyError(f"unknown built-in shape {name!r}; choose one of: {', '.join(sorted(BUILTIN_SHAPES))}")
    if name in GALLERY:  # the members' default directions (zero for a held member)
        return [tuple(float(c) for c in v) for v in joint_from_members(GALLERY[name]()).directions]
    d = BUILTIN_DIRECTIONS.get(name)
    return None if d is None else [tuple(v) for v in d]
