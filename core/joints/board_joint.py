"""Board joints: the corner of a carcass, boards meeting at their edges (issue 10 items 3-4).

When every member is a board (BOARD_RATIO: its thickness at most a third of its next side), the boards have
one thickness T, their thickness axes are pairwise perpendicular and every pair meets at an edge with flush
outer faces (the pair's corner prism, union ∩ both boards' slabs, is a full T x T square along the edge),
each part IS its board plus what a carcass joint gives it:

* Box-joint fingers along each shared edge: the corner prism is cut into segments along the edge, owned in
  turn by the two boards, each through the full section (fingers FINGER_SHARE x T long, at least
  min_feature, board_feature: the tool's 2R + C plus the clearance).  The corner cube of three boards goes to the first board.
* One lock per edge, near its middle, between fingers of both boards: the prism is mitred there (the plane
  of equal depth from both outer faces, normal t_i - t_j) and each board has a tongue on the mitre (a lock
  mitre): a step min_feature high across the mitre, its wall f over the receiver's outer face, reaching
  through the receiver to its inner face (where the tongue's end shows, flush), in a pocket of the receiver.

Directions: each board moves out along its outer face normal (away from the others).  Why tongues: with only
axis-aligned contacts (box fingers) the motion cone contains every per-axis rescaling of the motion, so
three boards never have a unique motion (docs/design.md, "Board joints").  A tongue's wall is parallel to
t_i - t_j and to the edge and faces the outer corner: it bounds the boards' speed difference on one side,
the other board's tongue on the other, so per edge the relative motion is fixed up to its speed; the
contact graph's translation DOF (core.model.rigidity) is 1.

cnc3 (tool radius R): setups per board: -t_k (the fingers, cut from the board's inner face) and per edge
the mitre's outward normal (the mitre, the tongues and their pockets).  A pocket's two edges along that axis
are rounds R (the tongue's convex R - C); a finger slot's two inside corners along -t_k get dogbones of
radius R (the mating finger stays square).  Clearance C: each board loses what lies within C of the boards before it
(their pieces grown by C), so every contact is a gap of C.  Lengths in mm.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import build123d as bd
import numpy as np

from core.joints.board_faces import merged_faces
from core.joints.held_node import HeldNode, HeldNodeError, _mortise, _one_solid, _oriented_box, _shape, style
from core.joints.members import Joint
from core.model.rigidity import translation_dof

BOARD_RATIO = 3.0  # a board: its thickness is at most this share of its next side
FINGER_SHARE = 2.0  # target finger length along an edge, in board thicknesses
LOCK_TONGUE = 2.0  # a lock tongue at least this many min_feature long along the edge
PLAIN_SHARE = 1 / 3  # without a tool: fingers, tongues and walls at least a third of the board (a carpenter's third)
BOARD_WHY = "board: its outer face normal"  # a direction the board joint chose (Joint.why)
SAME = 1e-6  # relative: equal thicknesses, perpendicular axes, flush faces, full corner squares


class BoardJointError(HeldNodeError):
    """Boards that the board joint cannot make (one line: which boards and why)."""


@dataclass
class BoardNode(HeldNode):
    """A board joint's parts and, built in the same pass, its nominal parts (no clearance, no dogbones: the
    exact tiling the checks compare against); nominal_parts None when the parts are the nominal ones."""


@dataclass
class Board:
    """A board: its outward unit normal o (away from the others), the offset of its outer face (o . p, mm)
    and its thickness T (mm).  a(p) = outer - o . p is a point's depth below the outer face (no point of the
    union lies above it: corner_prisms checks)."""

    o: np.ndarray
    outer: float
    thickness: float


@dataclass
class Edge:
    """Where boards i and j meet: the edge direction e (o_i x o_j), the outer corner line's point at e = 0,
    and the segments (e0, e1, kind, owner) along e (mm): kind "finger" or "lock"."""

    i: int
    j: int
    e: np.ndarray
    origin: np.ndarray
    segments: list[tuple[float, float, str, int]] = field(default_factory=list)


def is_board(frame) -> bool:
    """A member whose smallest side is at most 1/BOARD_RATIO of its next side."""
    h = np.sort(2 * frame.half)
    return bool(h[0] * BOARD_RATIO <= h[1])


def boards_of(joint: Joint) -> list[Board] | None:
    """The boards of a joint of 2-3 boards (None when some member is no board: not this construction);
    BoardJointError when they are boards that do not form a carcass corner."""
    if not 2 <= len(joint.members) <= 3 or not all(is_board(f) for f in joint.frames):
        return None
    out = []
    for k, f in enumerate(joint.frames):
        a = int(np.argmin(f.half))
        n, t = f.axes[a], 2 * float(f.half[a])
        others = np.mean([g.center for m, g in enumerate(joint.frames) if m != k], axis=0)
        side = float(n @ (others - f.center))
        if abs(side) <= t / 2:
            raise BoardJointError(
                f"board {k + 1} ({joint.labels[k]}) has the others on both faces, not on one side: a board "
                "joint takes boards meeting at their edges (a carcass corner)"
            )
        o = -np.sign(side) * n
        out.append(Board(o, float(o @ f.center) + t / 2, t))
    t0 = out[0].thickness
    for k, b in enumerate(out):
        if abs(b.thickness - t0) > SAME * t0:
            raise BoardJointError(
                f"board {k + 1} ({joint.labels[k]}) is {b.thickness:.4g} mm thick, board 1 {t0:.4g} mm: the "
                "board joint's lock mitres take boards of one thickness"
            )
        for m in range(k):
            if abs(float(b.o @ out[m].o)) > SAME:
                raise BoardJointError(
                    f"boards {m + 1} and {k + 1} are not perpendicular: the board joint takes boards at right angles"
                )
    return out


def board_directions(joint: Joint, boards: list[Board]) -> Joint:
    """The joint with each board's direction its outer face normal; BoardJointError when a member's given
    direction is another one (the user's choice is kept: the cone route designs it)."""
    dirs, why = joint.directions.copy(), list(joint.why)
    for k, b in enumerate(boards):
        if why[k] in ("given", "held: stays put"):
            if not np.allclose(dirs[k], b.o, atol=1e-9):
                raise BoardJointError(
                    f"member {k + 1} ({joint.labels[k]}) was given direction {np.round(dirs[k], 4).tolist()}: the "
                    f"board joint moves each board out along its outer face normal, {np.round(b.o, 4).tolist()} "
                    "here; give that direction or none"
                )
            continue
        dirs[k] = b.o + 0.0
        why[k] = f"{BOARD_WHY} {np.round(b.o, 4).tolist()}, away from the others"
    return replace(joint, directions=dirs, why=why)


def board_defaults(joint: Joint) -> Joint:
    """The joint with the board joint's directions (board_directions: each board's outer face normal) when
    the board joint takes its members, else unchanged: the defaults the API, CLI and workbench show are
    the ones the design uses.  A BoardJointError here only means "no board joint": the member axes stay, and
    core.joints.design's board_route reports why when the joint is designed."""
    try:
        boards = boards_of(joint)
        if boards is None:
            return joint
        corner_prisms(joint, boards)
        return board_directions(joint, boards)
    except BoardJointError:
        return joint


def _slab(joint: Joint, b: Board) -> bd.Solid:
    """The board's slab {outer - T <= o . p <= outer}, wider than the whole joint."""
    c = np.asarray(tuple(joint.shape.center()), dtype=float)
    size = 4 * joint.shape.bounding_box().diagonal
    xd = np.cross(b.o, np.eye(3)[int(np.argmin(np.abs(b.o)))])
    xd /= np.linalg.norm(xd)
    lo, hi = b.outer - b.thickness - float(b.o @ c), b.outer - float(b.o @ c)
    return _oriented_box(c, (xd, np.cross(b.o, xd), b.o), (-size, -size, lo), (size, size, hi))


def _extent(solid: bd.Shape, e: np.ndarray) -> tuple[float, float]:
    """(min, max) of e . p over the solid's vertices (mm; exact for the boxes met here)."""
    s = np.array([tuple(v) for v in solid.vertices()]) @ e
    return float(s.min()), float(s.max())


def _segments(lo: float, hi: float, i: int, j: int, t: float, min_feature: float) -> list:
    """Segments (e0, e1, kind, owner) of [lo, hi] along an edge: the lock (kind "lock", lock_length long,
    owner: the board whose finger flanks it at e0) between an odd count (at least 3) of equal fingers near
    FINGER_SHARE x t long, owned in turn from i at both ends.  The lock's flanks are fingers of both boards,
    so each board's tongue (_lock_pieces) lies beside a finger of the other board.  As short as it can be:
    its mitre's 45 degree strips are thinner than tau (the thin rule, docs/design.md section 18)."""
    lock = lock_length(min_feature)
    n = max(3, int(round((hi - lo - lock) / (FINGER_SHARE * t))))
    n += 1 - n % 2
    step = (hi - lo - lock) / n
    if step < min_feature:
        raise BoardJointError(
            f"the edge of boards {i + 1} and {j + 1} is {hi - lo:.4g} mm long: too short for 3 fingers of "
            f"{min_feature:.3g} mm and a lock of {lock:.3g} mm (board_feature: the tool's 2R + C or a third of "
            "the board, plus the clearance)"
        )
    p = n // 2  # fingers before the lock
    out = []
    for s in range(n):
        e0 = lo + s * step + (lock if s >= p else 0.0)
        if s == p:
            out.append((e0 - lock, e0, "lock", (i, j)[(p - 1) % 2]))
        out.append((e0, e0 + step, "finger", (i, j)[s % 2]))
    return out


PRISMS_KEPT = 4  # corner_prisms results kept: the defaults, the route and the build ask for the same joint's
_prisms: dict[tuple, tuple[bd.Shape, tuple[dict, bd.Shape | None]]] = {}


def corner_prisms(joint: Joint, boards: list[Board]) -> tuple[dict, bd.Shape | None]:
    """Per pair (i, j): (its corner prism: the union within both slabs, e = o_i x o_j, its extent along e mm),
    and the corner cube of three boards (None for two); BoardJointError when a pair does not meet at an edge
    with flush outer faces (the prism is no full T x T square along the edge).  Measured once per shape and
    boards (27 booleans for three boards): board_defaults, board_route and the build ask for the same."""
    key = (id(joint.shape), tuple((tuple(b.o.tolist()), b.outer, b.thickness) for b in boards))
    kept = _prisms.get(key)
    if kept is not None and kept[0] is joint.shape:  # the same object, not a new one at a reused id
        return kept[1]
    found = _corner_prisms(joint, boards)
    if len(_prisms) >= PRISMS_KEPT:
        _prisms.pop(next(iter(_prisms)))
    _prisms[key] = (joint.shape, found)
    return found


def _corner_prisms(joint: Joint, boards: list[Board]) -> tuple[dict, bd.Shape | None]:
    """corner_prisms, measured."""
    t = boards[0].thickness
    verts = np.array([tuple(v) for v in joint.shape.vertices()])
    for k, b in enumerate(boards):
        past = float((verts @ b.o).max()) - b.outer
        if past > SAME * t:
            raise BoardJointError(
                f"the others reach {past:.4g} mm past the outer face of board {k + 1} ({joint.labels[k]}): a board "
                "joint takes carcass corners with flush outer faces"
            )
    slabs = [_slab(joint, b) for b in boards]
    prisms = {}
    for i in range(len(boards)):
        for j in range(i + 1, len(boards)):
            q = _shape(_shape(joint.shape.intersect(slabs[i])).intersect(slabs[j]))
            e = np.cross(boards[i].o, boards[j].o)
            lo, hi = _extent(q, e) if q is not None and q.volume > 0 else (0.0, 0.0)
            if q is None or abs(q.volume - t * t * (hi - lo)) > SAME * t * t * max(hi - lo, t):
                raise BoardJointError(
                    f"boards {i + 1} and {j + 1} ({joint.labels[i]}, {joint.labels[j]}) do not meet at an edge "
                    "with flush outer faces (their corner is not a full square of their thickness); a board "
                    "joint takes carcass corners"
                )
            prisms[(i, j)] = (e, lo, hi)
    cube = None
    if len(boards) == 3:
        cube = _shape(_shape(_shape(joint.shape.intersect(slabs[0])).intersect(slabs[1])).intersect(slabs[2]))
        if cube is None or abs(cube.volume - t**3) > SAME * t**3:
            raise BoardJointError(
                "the three boards do not share a corner cube of their thickness; let them meet at one corner"
            )
    return prisms, cube


def _edges(joint: Joint, boards: list[Board], min_feature: float) -> tuple[list[Edge], bd.Shape | None]:
    """Every pair's Edge with its segments (stopping at the corner cube), and the cube (None for two boards)."""
    prisms, cube = corner_prisms(joint, boards)
    edges = []
    for (i, j), (e, lo, hi) in prisms.items():
        if cube is not None:  # the segments stop at the cube
            c0, c1 = _extent(cube, e)
            lo, hi = (lo, c0) if abs(c1 - hi) < abs(c0 - lo) else (c1, hi)
        a = np.array([boards[i].o, boards[j].o, e])
        origin = np.linalg.solve(a, [boards[i].outer, boards[j].outer, 0.0])
        edges.append(Edge(i, j, e, origin, _segments(lo, hi, i, j, boards[0].thickness, min_feature)))
    return edges, cube


def _segment_box(edge: Edge, boards: list[Board], e0: float, e1: float, g: float = 0.0) -> bd.Solid:
    """The corner prism of the edge between e0 and e1 (mm along e), both boards' full thickness, grown by g
    across the edge and into the boards (and a thickness out past their outer faces, where there is air)."""
    t = boards[edge.i].thickness
    axes = (edge.e, boards[edge.i].o, boards[edge.j].o)
    return _oriented_box(edge.origin, axes, (e0 - g, -t - g, -t - g), (e1 + g, t, t))


def _depth_box(joint: Joint, boards: list[Board], within: dict[int, float], beyond: dict[int, float]) -> bd.Solid:
    """{a_k <= within[k]} and {a_m >= beyond[m]} (a: the depth below a board's outer face, air outside
    included) as one box wider than the joint: the boards' normals are pairwise perpendicular (boards_of),
    so those half spaces meet in a box of their frame (one box, where intersecting half spaces took a
    boolean each)."""
    c = np.asarray(tuple(joint.shape.center()), dtype=float)
    size = 4 * joint.shape.bounding_box().diagonal
    a0 = boards[0].o
    a1 = boards[1].o
    axes = (a0, a1, np.cross(a0, a1))
    lo = [float(a @ c) - size for a in axes]
    hi = [float(a @ c) + size for a in axes]
    for k, b in enumerate(boards):
        j = int(np.argmax([abs(float(b.o @ a)) for a in axes]))
        sign = float(np.sign(b.o @ axes[j]))
        # o . x = outer - a: a <= depth is o . x >= outer - depth (up to size past the outer face)
        span = None
        if k in within:
            span = (b.outer - within[k], b.outer - within[k] + size)
        elif k in beyond:
            span = (b.outer - beyond[k] - size, b.outer - beyond[k])
        if span is not None:
            lo[j], hi[j] = sorted((sign * span[0], sign * span[1]))
    return _oriented_box(np.zeros(3), axes, lo, hi)


def board_feature(joint: Joint, tau: float, tool_feature: float, clearance: float) -> float:
    """The smallest finger, tongue and wall of a board joint (mm): cnc3 (tool_feature = 2R + C > 0) the tool's,
    otherwise tau up to PLAIN_SHARE of the board's thickness; plus the clearance (after it, fingers and tongues
    stay >= 2R wide, slots >= 2R + C).  Not tau in cnc3: tau bounds a SHARE of each part's area (the
    thin-material rule, docs/design.md section 7), which is judged on the final B-rep; a few hundred mm^2 of
    tongue against 1e5 mm^2 of board need not hold tau everywhere (18 mm boards could not: section 18)."""
    boards = boards_of(joint)
    if boards is None:
        raise BoardJointError("the board joint takes 2-3 members that are all boards")
    plain = min(tau, PLAIN_SHARE * boards[0].thickness)
    return (tool_feature if tool_feature > 0 else plain) + clearance


def lock_size(thickness: float, min_feature: float) -> tuple[float, float]:
    """(m, h) mm of a lock step: its wall across the mitre m from the outer corner (along the mitre), the
    owner's tongue h = f high off the mitre; the receiver keeps f over the tongue (m - h = sqrt2 f, to its
    outer face).  BoardJointError when the wall's top leaves the owner's board (m + h > sqrt2 T)."""
    f, r2 = min_feature, np.sqrt(2.0)
    h = f
    m = h + r2 * f
    if m + h > r2 * thickness:
        need = (m + h) / r2
        raise BoardJointError(
            f"{thickness:.4g} mm boards are too thin for a lock mitre of {f:.3g} mm (the tool's 2R + C or a third "
            f"of the board, plus the clearance); use boards at least {need:.4g} mm thick, or a smaller --tool-radius"
        )
    return m, h


def lock_length(min_feature: float) -> float:
    """The shortest lock (mm along the edge): two tongues LOCK_TONGUE f long (in cnc3 their walls across
    the mitre stay 2f - 2R = 2R + 4C flat between their rounds R), f apart and f/2 in from the flanking
    fingers (clear of those slots' dogbones, which reach R (1 - 1/sqrt2) + C into the lock)."""
    return (2 * LOCK_TONGUE + 2) * min_feature


def _tongue(edge: Edge, boards: list[Board], owner: int, recv: int, span, thickness: float, f: float, radius: float):
    """A function grow -> the owner's tongue across the mitre over span (e0, e1) along the edge, grown by
    grow mm: u in [-1, h] off the mitre (into the receiver), from the wall at m along the mitre through the
    receiver to past its inner face; rounds of radius R (+ grow) on its edges along u."""
    oo, orr = boards[owner].o, boards[recv].o
    u = (orr - oo) / np.linalg.norm(orr - oo)  # the mitre's normal, into the receiver
    w = -(oo + orr) / np.linalg.norm(oo + orr)  # along the mitre, from the outer corner inwards
    v3 = np.cross(u, w)
    s = float(v3 @ edge.e)
    m, h = lock_size(thickness, f)
    far = np.sqrt(2.0) * thickness + h + radius + 1.0  # past the receiver's inner face (there: air)
    lo = np.array([-1.0, m, min(s * span[0], s * span[1])])
    hi = np.array([h, far, max(s * span[0], s * span[1])])

    made: dict[float, bd.Solid] = {}  # the exact tongue is both the owner's piece and the receiver's cut

    def tongue(grow: float) -> bd.Solid:
        if grow not in made:
            made[grow] = _mortise(edge.origin, (u, w, v3), lo - grow, hi + grow, radius + grow if radius > 0 else 0.0)
        return made[grow]

    record = {
        "kind": "lock step",
        "owner": owner + 1,
        "width_mm": span[1] - span[0],
        "depth_mm": h,
        "wall_mm": float(m),
    }
    return tongue, record


def _lock_pieces(edge: Edge, boards: list[Board], seg, f: float, radius: float, g: float = 0.0):
    """The lock of an edge (a segment of kind "lock"): the segment mitred, and on the mitre two steps with
    opposite owners (the lock mitre): each a tongue of one board across the mitre into the other, through it
    to its inner face; the wall where a tongue leaves the mitre faces the outer corner, so each tongue fixes
    one sign of the boards' speed difference and the two fix it.  Returns ({board: its pieces}, {board: the
    tongue of the other board to take out of its slab piece}, records); pieces grown by g mm.  Grown (g > 0),
    only the earlier board's: the later one's grown pieces cut only boards after it, and none comes near
    the lock (it lies between fingers, away from the corner cube)."""
    from core.joints.held_node import _half_space

    e0, e1, _, flank = seg
    x, y = flank, edge.j if flank == edge.i else edge.i  # x's finger flanks the lock at e0, y's at e1
    t = boards[x].thickness
    inset = f / 2
    length = LOCK_TONGUE * f
    # beside x's finger: y's tongue (inside x, which surrounds it); beside y's finger: x's tongue
    spans = {y: (e0 + inset, e0 + inset + length), x: (e1 - inset - length, e1 - inset)}
    tongues, records = {}, []
    for owner, recv in ((y, x), (x, y)):
        tongues[owner], rec = _tongue(edge, boards, owner, recv, spans[owner], t, f, radius)
        records.append(rec)
    box = _segment_box(edge, boards, e0, e1, g)
    size = 4 * box.bounding_box().diagonal
    pieces, taken = {}, {}
    for k, other in ((x, y), (y, x)):
        if g > 0 and k > other:
            continue
        u = (boards[other].o - boards[k].o) / np.linalg.norm(boards[other].o - boards[k].o)  # k's mitre normal
        taken[k] = tongues[other](-g)
        half = _shape(box.intersect(_half_space(edge.origin + g * u, -u, size)))
        pieces[k] = [_shape(half.cut(taken[k])), tongues[k](g)]
        if g > 0:  # other, the later board, gives way to k around its tongue's nose
            span = (spans[other][0] + g, spans[other][1] - g)
            pieces[k].append(_nose_relief(edge, boards, other, k, span, f, radius, g))
    return pieces, taken, records


def _nose_relief(edge: Edge, boards: list[Board], owner: int, recv: int, span, f: float, radius: float, g: float):
    """Where a tongue's nose lies flush with its receiver's inner face and the owner gives way: the owner's
    inner face beside the nose, f out from the receiver's and g deep (rounds R along the owner's normal at
    its far corners), taken by the receiver's grown pieces.  Without it the owner keeps g less there than
    beside the receiver's slab elsewhere (where that slab's corner is), a step of g that ends in two sharp
    corners; taken only g wide, a slot g wide beside the nose."""
    from core.joints.held_node import _half_space

    t = boards[owner].thickness
    oo, orr = boards[owner].o, boards[recv].o
    e3 = np.cross(oo, orr)
    s = float(e3 @ edge.e)
    lo = np.array([-(t + 1.0), -(t + f), min(s * span[0], s * span[1])])  # coordinates along (oo, orr, e3)
    hi = np.array([-(t - g), -t + radius + 1.0, max(s * span[0], s * span[1])])
    box = _mortise(edge.origin, (oo, orr, e3), lo, hi, radius)
    on_face = edge.origin - t * orr + 0.5 * (span[0] + span[1]) * edge.e  # on recv's inner face, by the relief
    beyond = _half_space(on_face, -orr, 4 * box.bounding_box().diagonal)
    return _shape(box.intersect(beyond))


def _dogbones(edge: Edge, boards: list[Board], radius: float, gap: float, ends):
    """Per finger slot (a segment of one board), the dogbones of the other board: (board, cylinder, record)
    at each slot end where that board has material beyond it (a finger, the lock, its cube); centred
    R from the slot's inside corner (clearance included) along the bisector into the slot."""
    out = []
    segs = edge.segments
    for n, (e0, e1, kind, owner) in enumerate(segs):
        if kind != "finger":
            continue
        k = edge.j if owner == edge.i else edge.i  # the board with the slot
        ok, oj = boards[k].o, boards[owner].o
        t = boards[k].thickness
        g = gap if k > owner else 0.0  # the later board gives way: its slot is the clearance larger
        for end, ec, sgn, beyond in ((0, e0 - g, 1.0, n > 0), (1, e1 + g, -1.0, n < len(segs) - 1)):
            if not (beyond or ends[end] == k):
                continue
            # the corner: at the slot's end, on its floor (the owner's inner face plane, gap below it)
            corner = edge.origin + ec * edge.e - (t + g) * oj
            centre = corner + radius * (sgn * edge.e + oj) / np.sqrt(2.0)
            start = centre + 1.0 * ok  # from 1 mm outside the board's outer face, through it
            cyl = bd.Solid.make_cylinder(
                radius, t + 2.0, bd.Plane(origin=tuple(start), x_dir=tuple(edge.e), z_dir=tuple(-ok))
            )
            out.append(
                (k, cyl, {"edge": [edge.i + 1, edge.j + 1], "corner_mm": corner.tolist(), "axis": (-ok).tolist()})
            )
    return out


def _pieces(
    joint: Joint, boards: list[Board], edges: list[Edge], min_feature: float, radius: float, g: float, skip_last=False
):
    """Per board the solids whose union (within the shape) is its part, each grown by g mm (0: exact, they
    tile the shape): its own slab beyond the others' inner faces, its segments of every corner prism and,
    for board 1, the corner cube; and the tongues' records.  skip_last: the last board's list stays empty (the
    clearance pass cuts no board by it)."""
    t = boards[0].thickness
    last = len(boards) - 1 if skip_last else None
    pieces: list[list] = []
    for k, b in enumerate(boards):
        if k == last:
            pieces.append([])
            continue
        # its slab (within T + g of its outer face) beyond the others' inner faces (less g)
        pieces.append([_depth_box(joint, boards, {k: t + g}, {m: t - g for m in range(len(boards)) if m != k})])
    if len(boards) == 3:  # the corner cube: within T (+ g) of all three outer faces
        pieces[0].append(_depth_box(joint, boards, {m: t + g for m in range(3)}, {}))
    steps = []
    into: list[list] = [[] for _ in boards]  # per board: the other boards' tongues through its slab
    for edge in edges:
        for seg in edge.segments:
            if seg[2] == "finger":
                pieces[seg[3]].append(_segment_box(edge, boards, seg[0], seg[1], g))
                continue
            own, taken, records = _lock_pieces(edge, boards, seg, min_feature, radius, g)
            for k, ps in own.items():
                pieces[k] += ps
                into[k].append(taken[k])
            steps += [{"edge": [edge.i + 1, edge.j + 1]} | r for r in records]
    for k, tongues in enumerate(into):  # a tongue reaches through its receiver's slab piece to its inner face
        if k != last and tongues:
            if g > 0:  # only within the slab: the slab piece grown past its inner face gives the owner there the
                # same gap C as beside the tongue (a step of C at the tongue's ends would be a sharp corner)
                slab = _slab(joint, boards[k])
                tongues = [_shape(tg.intersect(slab)) for tg in tongues]
            pieces[k][0] = _shape(pieces[k][0].cut(*tongues))
    if last is not None:
        pieces[last] = []
    return pieces, steps


def _parts(joint: Joint, boards: list[Board], edges: list[Edge], min_feature: float, radius: float, gap: float):
    """(parts, exact parts, tongue records): the exact parts (they tile the shape), and with a gap (mm) each
    less the pieces of the boards before it grown by the gap (they contain those boards grown by it, so every
    pair is at least C = gap apart; a later board gives way)."""
    exact, steps = _pieces(joint, boards, edges, min_feature, radius, 0.0)
    with bd.SkipClean():  # a finger's faces stay apart from its board's (input) faces: the cnc3 checker
        # tells cut faces from the input's own surface face by face
        fused = [
            _one_solid(_shape(ps[0].fuse(*ps[1:])).intersect(joint.shape), f"board {k + 1}")
            for k, ps in enumerate(exact)
        ]
    # one face per flat and round before the cuts (fewer faces: faster booleans and checks)
    parts = exact_parts = [merged_faces(p, joint.shape) for p in fused]
    if gap > 0:
        grown, _ = _pieces(joint, boards, edges, min_feature, radius, gap, skip_last=True)
        with bd.SkipClean():
            parts = [parts[0]] + [
                _give_way(p, [s for ps in grown[:k] for s in ps], k) for k, p in enumerate(parts) if k > 0
            ]
    return parts, exact_parts, steps


def _give_way(part: bd.Solid, grown: list, k: int) -> bd.Solid:
    """Board k's part less the earlier boards' grown pieces, cut only by those whose bounding boxes meet the
    part's: the others cannot touch it, and the boolean's time grows with its tools (the lock and fingers of
    one edge never meet the third board but at the corner)."""
    a = part.bounding_box()

    def meets(tool) -> bool:
        b = tool.bounding_box()
        return all(getattr(b.min, c) <= getattr(a.max, c) and getattr(a.min, c) <= getattr(b.max, c) for c in "XYZ")

    tools = [s for s in grown if meets(s)]
    return _one_solid(part.cut(*tools), f"board {k + 1}") if tools else part


def _edge_ends(edge: Edge, cube, cube_owner: int) -> tuple[int | None, int | None]:
    """Which board has material beyond each end of the edge's segments: the cube's owner at the cube's end."""
    if cube is None:
        return None, None
    c0, c1 = _extent(cube, edge.e)
    lo, hi = edge.segments[0][0], edge.segments[-1][1]
    return (cube_owner, None) if abs(c1 - lo) < abs(c0 - hi) else (None, cube_owner)


def board_setups(boards: list[Board], edges: list[Edge]) -> list[list[np.ndarray]]:
    """Per board: -o_k (its fingers, cut from its inner face) and each mitre's outward normal."""
    out = []
    for k, b in enumerate(boards):
        axes = [-b.o + 0.0]
        for edge in edges:
            if k in (edge.i, edge.j):
                other = boards[edge.j if k == edge.i else edge.i].o
                axes.append((other - b.o) / np.linalg.norm(other - b.o) + 0.0)
        out.append(axes)
    return out


def _check_boards(joint: Joint, parts: list) -> None:
    """Each part lies within its board's box grown by the board's thickness (the parts ARE the boards)."""
    for k, (p, m) in enumerate(zip(parts, joint.members)):
        a, b = p.bounding_box(), m.solid.bounding_box()
        t = 2 * float(joint.frames[k].half.min()) + 1e-6
        if any(getattr(a.min, c) < getattr(b.min, c) - t or getattr(a.max, c) > getattr(b.max, c) + t for c in "XYZ"):
            raise BoardJointError(
                f"part {k + 1} ({joint.labels[k]}) reaches beyond its board by more than the board's thickness: "
                "the boards do not form a carcass corner"
            )


def board_joint_parts(joint: Joint, min_feature: float, tool_radius: float = 0.0, clearance: float = 0.0) -> BoardNode:
    """Split the boards' union into the boards with fingers and lock mitres (module docstring); BoardJointError.

    min_feature: the smallest finger, tongue and wall (mm; board_feature).
    tool_radius: > 0 for cnc3 (mm): a tongue's pocket gets rounds R along its setup axis (the tongue R - C), and
    every finger slot's inside corners dogbones of radius R.
    clearance: the gap (mm) on every contact (each board loses what lies within it of the boards before it)."""
    boards = boards_of(joint)
    if boards is None:
        raise BoardJointError("the board joint takes 2-3 members that are all boards")
    joint = board_directions(joint, boards)
    d = np.asarray(joint.directions, dtype=float)
    pairs = [(i, j) for i in range(len(boards)) for j in range(i + 1, len(boards))]
    dof = translation_dof(d, pairs)
    if dof != 1:  # before any boolean: a lock on every edge fixes each pair's relative motion
        raise BoardJointError(f"the locked edges leave the boards' contact graph {dof} translation DOF, not 1")
    edges, cube = _edges(joint, boards, min_feature)
    parts, exact, steps = _parts(joint, boards, edges, min_feature, tool_radius, clearance)
    bones: list[list[dict]] = [[] for _ in boards]
    bone_volume = 0.0
    if tool_radius > 0:
        cuts: list[list] = [[] for _ in boards]
        for edge in edges:
            for k, cyl, rec in _dogbones(edge, boards, tool_radius, clearance, _edge_ends(edge, cube, 0)):
                cuts[k].append(cyl)
                bones[k].append(rec | {"radius_mm": tool_radius})
        with bd.SkipClean():  # as in _parts: faces stay apart
            cut = [_one_solid(p.cut(*c), f"board {k + 1}") if c else p for k, (p, c) in enumerate(zip(parts, cuts))]
        bone_volume = float(sum(p.volume - q.volume for p, q in zip(parts, cut)))
        parts = cut
    if parts is not exact:  # the cuts' seams merged too
        parts = [merged_faces(p, joint.shape) for p in parts]
    _check_boards(joint, parts)
    t = boards[0].thickness  # a finger is as deep as its board is thick
    fingers = [
        {"edge": [e.i + 1, e.j + 1], "kind": "finger", "owner": seg[3] + 1, "width_mm": seg[1] - seg[0], "depth_mm": t}
        for e in edges
        for seg in e.segments
        if seg[2] == "finger"
    ]
    style(parts, joint)
    if exact is not parts:
        style(exact, joint)
    record = {
        "partition": "board joint",
        "why": "every member is a board and they meet at their edges (a carcass corner): each part is its "
        "board with box-joint fingers along each shared edge and a lock mitre near the middle of it (its "
        f"tongues' walls fix each pair's relative motion; contact graph translation DOF {dof})",
        "held": None,
        "edges": [
            {
                "boards": [e.i + 1, e.j + 1],
                "segments": len(e.segments),
                "finger_mm": e.segments[0][1] - e.segments[0][0],
            }
            for e in edges
        ],
        "teeth": steps + fingers,
        "dogbones": sum(len(b) for b in bones),
        "dogbone_volume_mm3": bone_volume,
        "min_feature_mm": min_feature,
        "contact_graph": [[a + 1, b + 1] for a, b in pairs],
        "translation_dof": dof,
    }
    node = BoardNode(parts, d, -1, pairs, dof, record, nominal_parts=None if exact is parts else exact)
    node.setups = board_setups(boards, edges)
    node.dogbones = bones
    return node


def board_route(joint: Joint, options: dict) -> tuple[Joint | None, str | None]:
    """(the joint with board directions, None) when core.joints.design should build a board joint; (None,
    why not) for boards this construction refuses (the cone route designs them); (None, None) when the
    members are not all boards.  A board joint is designed in one step without --fillet."""
    try:
        boards = boards_of(joint)
        if boards is None:
            return None, None
        corner_prisms(joint, boards)
        if (options.get("stage") or "full") != "full" or float(options.get("fillet") or 0.0) != 0.0:
            return None, "not a board joint: it is designed in one step (--stage full) without --fillet"
        return board_directions(joint, boards), None
    except BoardJointError as exc:
        return None, f"not a board joint: {exc}"
