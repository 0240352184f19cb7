"""Separating steps: the acute wedges a cone plane leaves at the surface, given to the neighbour
(docs/design.md section 7, "Separating steps").

Where the cone plane Pi_AB meets the input's surface at an angle theta < 90 deg on A's side, A keeps
a wedge thinner than tau over a strip tau cot(theta) wide.  A step gives that wedge to B: W is a convex
prism along the interface curve, bounded by a step plane perpendicular to the surface at
w = WIDEN tau cot(theta) from the curve (outward normal m, the surface tangent towards A), a cap above
the surface (normal n_s, the surface normal) and end planes along the curve (normals in Pi_AB).
S = F_A & W goes to B.  Each outward normal u of W has (t_A - t_B).u >= 0 (m: |t_A - t_B| sin theta;
n_s: |t_A - t_B| cos theta; ends: 0), so every new A-B contact separates or slides; where S would touch
a third part k of A through Pi_Ak with a blocking normal, W is clipped by a plane through Pi_AB & Pi_Ak
with its normal in Pi_AB (sliding).  The motion's uniqueness comes from the teeth and is kept; the
final B-rep is verified as always.  On a flat face one step is exact; a curved interface curve gets
one step per stretch whose surface normals lie within FACET_DEG of each other.

Regions still tile space: F_i' = (F_i minus the W's it loses) union the S's it gains, the S's taken
from one part made disjoint.  With clearance c every face of W moves back by c/2 on each side.
Lengths in mm, angles in degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.fabrication.thickness import MAX_EXCESS

from core.model.cones import ConePartition
from core.model.interface import InterfaceModel, SeparatingStep

MAX_ANGLE = 60.0  # wedges at the surface below this angle get a step (cot 60 = 0.58: narrower strips are left)
MIN_ANGLE = 10.0  # a grazing plane's strip is capped at tau cot 10 = 5.7 tau
WIDEN = 1.25  # the step lies this much beyond the strip where the wedge is exactly tau thick
FACET_DEG = 20.0  # surface normals of one step's stretch differ by at most this
MAX_STEPS = 12  # more steps than this (curved interface curves) are built only when the bare cones with them
# keep the rule: each B-rep realization of a curved shape with 15-30 stepped cone faces took minutes (torus,
# teddy at the rule's centre), and its candidates still failed
SEAT_REL = 1e-5  # a mesh S reaches this share of the box diagonal into its gainer's cone (a union of
# two merely touching meshes can stay two shells)


def _crossings(vertices: np.ndarray, triangles: np.ndarray, n: np.ndarray, c: np.ndarray):
    """Triangles the plane n.(x - c) = 0 crosses: their indices, the crossing segments' end points
    (r, 2, 3), and the triangles' unit outward normals."""
    sd = (vertices - c) @ n
    s = sd[triangles]
    hit = np.where((s.min(axis=1) < 0) & (s.max(axis=1) > 0))[0]
    ends = np.zeros((len(hit), 2, 3))
    for r, t in enumerate(hit):
        pts = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            sa, sb = s[t, a], s[t, b]
            if (sa < 0) != (sb < 0):
                pa, pb = vertices[triangles[t, a]], vertices[triangles[t, b]]
                pts.append(pa + (sa / (sa - sb)) * (pb - pa))
        ends[r] = (pts[0], pts[-1])
    tri = vertices[triangles[hit]]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = cross / np.maximum(np.linalg.norm(cross, axis=1), 1e-300)[:, None]
    return hit, ends, normals


def _components(tris: np.ndarray, triangles: np.ndarray) -> list[np.ndarray]:
    """Groups of rows of `tris` (triangle indices) connected through shared edges."""
    parent = list(range(len(tris)))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    seen: dict[tuple[int, int], int] = {}
    for r, t in enumerate(tris):
        v = triangles[t]
        for a, b in ((v[0], v[1]), (v[1], v[2]), (v[2], v[0])):
            key = (min(a, b), max(a, b))
            if key in seen:
                parent[find(r)] = find(seen[key])
            else:
                seen[key] = r
    roots = np.array([find(r) for r in range(len(tris))])
    return [np.where(roots == q)[0] for q in np.unique(roots)]


def _stretches(normals: np.ndarray, lens: np.ndarray) -> list[np.ndarray]:
    """Rows split greedily into groups whose normals lie within FACET_DEG of the group's seed (the
    longest remaining crossing)."""
    left = np.arange(len(normals))
    out = []
    cos_max = np.cos(np.radians(FACET_DEG))
    while len(left):
        seed = left[np.argmax(lens[left])]
        take = normals[left] @ normals[seed] >= cos_max
        out.append(left[take])
        left = left[~take]
    return out


def _wedge(n: np.ndarray, ends: np.ndarray, normals: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray] | None:
    """W for one stretch of the curve (segments `ends` (r, 2, 3) on triangles of outward `normals`) as
    rows u.x <= b (outward u), n the unit normal of Pi_AB into the loser A; None when the stretch's
    mean surface normal meets n at 90 deg or more."""
    lens = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    ns = (lens[:, None] * normals).sum(axis=0)
    ns /= np.linalg.norm(ns)
    c = float(n @ ns)
    if c <= 0:
        return None
    m = n - c * ns
    m /= np.linalg.norm(m)
    e = np.cross(n, ns)
    e /= np.linalg.norm(e)
    p0 = (lens[:, None] * ends.mean(axis=1)).sum(axis=0) / max(float(lens.sum()), 1e-300)
    cos_k = np.clip(normals @ n, 0.0, np.cos(np.radians(MIN_ANGLE)))
    widths = WIDEN * tau * cos_k / np.sqrt(1 - cos_k**2)  # WIDEN tau cot(theta_k)
    d = ends - p0  # (r, 2, 3)
    s = float((d @ m + widths[:, None]).max())
    cap = float((d @ ns).max()) + tau
    along = d @ e
    lo, hi = float(along.min()) - s, float(along.max()) + s  # neighbouring stretches overlap
    rows = np.array([m, ns, e, -e])
    return rows, rows @ p0 + np.array([s, cap, hi, -lo])


def plan_steps(shape, partition: ConePartition, tau: float, max_angle: float = MAX_ANGLE) -> list[SeparatingStep]:
    """The separating steps for every acute wedge (< max_angle deg) the cone planes of `partition` leave on
    `shape`'s surface (build123d Solid, measured on the tessellation the thin rule uses), in a fixed
    order: pairs as in the partition, then stretches longest first."""
    from core.fabrication.thickness import input_thinness

    _, (verts, tris, _defl) = input_thinness(shape, tau)
    centre, dirs = partition.center, partition.directions
    eps = 1e-6 * float(np.linalg.norm(verts.max(axis=0) - verts.min(axis=0)))
    cos_max = np.cos(np.radians(max_angle))
    steps: list[SeparatingStep] = []
    for a, b in partition.pairs:
        n_ab = partition.pair_normal(a, b)  # into a
        hit, ends, normals = _crossings(verts, tris, n_ab, centre)
        mids = ends.mean(axis=1)
        lens = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
        on_face = (partition.cell_of(mids + eps * n_ab) == a) & (partition.cell_of(mids - eps * n_ab) == b)
        for loser, gainer, n in ((a, b, n_ab), (b, a, -n_ab)):
            keep = np.where(on_face & (normals @ n > cos_max))[0]
            if len(keep) == 0:
                continue
            for comp in _components(hit[keep], tris):
                rows = keep[comp]
                for group in _stretches(normals[rows], lens[rows]):
                    g = rows[group]
                    w = _wedge(n, ends[g], normals[g], tau)
                    if w is None:
                        continue
                    normals_w, offsets_w = _clip_junctions(partition, loser, gainer, *w)
                    steps.append(SeparatingStep(loser, gainer, normals_w, offsets_w))
    for st in steps:
        if np.any(st.normals @ (dirs[st.loser] - dirs[st.gainer]) < -1e-9 * np.linalg.norm(dirs).max()):
            raise AssertionError("a separating step has a blocking face")  # the construction excludes it
    return steps


def _clip_junctions(
    partition: ConePartition, loser: int, gainer: int, rows: np.ndarray, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """W clipped away from every other neighbour k of the loser A where S would touch k through Pi_Ak
    with a blocking normal ((t_B - t_k).(t_A - t_k) < 0): by the plane through Pi_AB & Pi_Ak whose
    normal lies in Pi_AB (an A-B face there slides)."""
    d = partition.directions
    n = partition.pair_normal(loser, gainer)
    extra_u, extra_b = [], []
    for k in partition.neighbours(loser):
        if k == gainer or (d[gainer] - d[k]) @ (d[loser] - d[k]) >= 0:
            continue
        q = partition.pair_normal(loser, k)  # into A from k
        q = q - (q @ n) * n
        if np.linalg.norm(q) < 1e-9:
            continue
        q /= np.linalg.norm(q)
        extra_u.append(-q)
        extra_b.append(float(-q @ partition.center))
    if not extra_u:
        return rows, offsets
    return np.vstack([rows, extra_u]), np.concatenate([offsets, extra_b])


def loser_rows(partition: ConePartition, step: SeparatingStep, clearance: float, seat: float):
    """F_loser's half-spaces for S (rows a.x <= b): moved back by c/2 from every neighbour but the
    gainer, and reaching c + seat beyond Pi_AB into the gainer's side, so S overlaps the gainer's cone."""
    h = clearance / 2
    rows, rhs = [], []
    for k in partition.neighbours(step.loser):
        n = partition.pair_normal(step.loser, k)
        shift = -clearance - seat if k == step.gainer else h
        rows.append(-n)
        rhs.append(-(n @ partition.center) - shift)
    return np.array(rows), np.array(rhs)


def step_polytopes(
    partition: ConePartition, steps: list[SeparatingStep], lo, hi, clearance: float = 0.0, seat: float = 0.0
):
    """The convex pieces (rows a.x <= b, inside the box lo..hi) the cones change by, with clearance c
    (seat mm: how far S reaches into the gainer's cone beyond the gap; meshes need > 0 to join):
    removed[i]: W's (grown by c/2) cut from part i's cone; gained: (gainer, piece, minus) with piece
    S = F_loser & W (shrunk by c/2) fused to the gainer's cone after `minus` (the W's, grown, of the
    same loser's earlier gainers) is cut from it."""
    from core.realize.primitives import box_halfspaces

    box_a, box_b = box_halfspaces(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
    h = clearance / 2
    removed: dict[int, list] = {}
    gained = []
    earlier: dict[int, list] = {}  # loser -> [(gainer, grown W)]
    for st in steps:
        grown = (np.vstack([st.normals, box_a]), np.concatenate([st.offsets + h, box_b]))
        removed.setdefault(st.loser, []).append(grown)
        fa, fb = loser_rows(partition, st, clearance, seat)
        piece = (np.vstack([st.normals, fa, box_a]), np.concatenate([st.offsets - h, fb, box_b]))
        minus = [w for g, w in earlier.get(st.loser, []) if g != st.gainer]
        gained.append((st.gainer, piece, minus))
        earlier.setdefault(st.loser, []).append((st.gainer, grown))
    return removed, gained


def has_interior(a: np.ndarray, b: np.ndarray) -> bool:
    """Has {a.x <= b} an interior?  (A step's S may be empty: its wedge lies beyond the loser's cone.)"""
    from scipy.optimize import linprog

    norms = np.linalg.norm(a, axis=1)
    res = linprog(
        np.append(np.zeros(3), -1.0),
        A_ub=np.hstack([a, norms[:, None]]),
        b_ub=b,
        bounds=[(None, None)] * 3 + [(None, 1e9)],
        method="highs-ds",
    )
    return res.status == 0 and -res.fun > 1e-9 * max(1.0, float(np.abs(b).max()))


def stepped_cones_brep(cones: list, partition: ConePartition, steps: list[SeparatingStep], lo, hi, clearance: float):
    """The cone solids (build123d) with the steps applied (see step_polytopes)."""
    from core.realize.booleans import cut, fuse, single
    from core.realize.polyhedra import convex_from_halfspaces

    removed, gained = step_polytopes(partition, steps, lo, hi, clearance)
    out = list(cones)
    for i, ws in removed.items():  # one boolean per part: its W's together
        out[i] = single(cut(out[i], [convex_from_halfspaces(*w) for w in ws if has_interior(*w)])[0])
    gains: dict[int, list] = {}
    for gainer, piece, minus in gained:
        if not has_interior(*piece):
            continue
        s = convex_from_halfspaces(*piece)
        if minus:
            s = single(cut(s, [convex_from_halfspaces(*w) for w in minus if has_interior(*w)])[0])
        gains.setdefault(gainer, []).append(s)
    for gainer, pieces in gains.items():
        out[gainer] = single(fuse(out[gainer], pieces)[0])
    return out


def stepped_cones_manifold(cones: list, partition: ConePartition, steps: list[SeparatingStep], lo, hi, clearance=0.0):
    """The cone manifolds (manifold3d) with the steps applied (see step_polytopes)."""
    import manifold3d as mf

    from core.realize.polyhedra import halfspace_vertices

    def hull(w) -> mf.Manifold:
        return mf.Manifold.hull_points(halfspace_vertices(*w)[0])

    seat = SEAT_REL * float(np.linalg.norm(np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)))
    removed, gained = step_polytopes(partition, steps, lo, hi, clearance, seat)
    out = list(cones)
    for i, ws in removed.items():
        out[i] = out[i] - mf.Manifold.batch_boolean([hull(w) for w in ws if has_interior(*w)], mf.OpType.Add)
    for gainer, piece, minus in gained:
        if not has_interior(*piece):
            continue
        s = hull(piece)
        for w in minus:
            if has_interior(*w):
                s = s - hull(w)
        out[gainer] = out[gainer] + s
    return out


def retry_with_steps(shape, model: InterfaceModel, partition: ConePartition, tau: float, screen, first: tuple):
    """The pre-screen's verdict `first` = screen(model) (record, model, reason, rounds), or, when it
    refused the candidate and the bare cone faces alone clearly break the thin rule (teeth cannot
    repair that), screen(model with separating steps).  Candidates the pre-screen passes, and thin
    material the teeth make, are left alone, so designs that were valid stay identical.  More than
    MAX_STEPS steps are built only when the bare cones with their steps keep the rule itself (the
    B-rep booleans of many steps cost minutes: worth it only where the cone faces then pass)."""
    import copy

    if first[2] is None or model.steps:
        return first
    plan = bare_plan(shape, partition, tau)
    if not plan.bare_fails:
        return first
    steps = plan.steps
    if not steps or (len(steps) > MAX_STEPS and not plan.stepped_ok):
        first[0]["separating_steps"] = {
            "steps": len(steps),
            "built": False,
            "max_steps": MAX_STEPS,
            "stepped_bare_excess": plan.stepped_excess,
        }
        return first
    stepped = copy.deepcopy(model)
    stepped.steps = steps
    cleared = clear_teeth(stepped, tau)
    record, new_model, reason, used = screen(stepped)
    record["separating_steps"] = {
        "steps": len(steps),
        "built": True,
        "bare_cones_excess": plan.bare_excess,
        "stepped_bare_excess": plan.stepped_excess,
        "without_steps": first[2],
        "teeth_moved": cleared,
    }
    return record, new_model, reason, used


@dataclass
class BarePlan:
    """The cone faces alone around a centre: do they clearly break the thin rule (bare_fails), their
    worst part's excess (fraction), the steps planned for them, and the worst excess with those steps
    (None: no steps)."""

    bare_fails: bool
    bare_excess: float
    steps: list[SeparatingStep]
    stepped_excess: float | None

    @property
    def stepped_ok(self) -> bool:
        """The bare cones with their steps keep the rule itself (not just the pre-screen's allowance)."""
        return self.stepped_excess is not None and self.stepped_excess <= MAX_EXCESS


def bare_plan(shape, partition: ConePartition, tau: float) -> BarePlan:
    """BarePlan of `partition`'s cone faces on `shape` (build123d Solid), computed once per shape, centre,
    directions and tau: every candidate of a design shares its cones, so a refused row pays the mesh
    splits once instead of once per candidate."""
    from core.realize.thin_prescreen import bare_cones

    key = (id(shape), partition.center.tobytes(), partition.directions.tobytes(), float(tau))
    hit = _PLANS.get(key)
    if hit is not None and hit[0] is shape:
        return hit[1]
    bare = bare_cones(shape, partition, partition.center, tau)
    excess = float(bare.report.worst.excess) if bare.report.worst else 0.0
    steps = plan_steps(shape, partition, tau) if bare.fails else []
    stepped = stepped_bare_excess(shape, partition, steps, tau) if steps else None
    plan = BarePlan(bare.fails, excess, steps, stepped)
    if len(_PLANS) >= 4:
        _PLANS.pop(next(iter(_PLANS)))
    _PLANS[key] = (shape, plan)  # the shape is kept so its id is not reused while cached
    return plan


_PLANS: dict[tuple, tuple] = {}


def stepped_bare_excess(shape, partition: ConePartition, steps: list[SeparatingStep], tau: float) -> float:
    """The worst part's excess thin share (fraction) of the cone faces alone with `steps`, on the mesh split."""
    from core.model.interface import PairInterface, ReferenceSphere
    from core.realize.thin_prescreen import thin_prescreen

    bare = InterfaceModel(
        partition.directions,
        ReferenceSphere(partition.center, 1.0),
        [PairInterface(i, j, partition.pair_normal(i, j), []) for i, j in partition.pairs],
        list(steps),
    )
    worst = thin_prescreen(shape, bare, partition, tau).report.worst
    return float(worst.excess) if worst is not None else 0.0


def owner_with_steps(steps: list[SeparatingStep], cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The part each point belongs to once the steps are applied, from its cone `cells` (nominal, no
    clearance): a point of a loser's cone inside a step's W goes to that step's gainer, the first
    such step of that loser winning (as step_polytopes makes them disjoint)."""
    out = cells.copy()
    taken = np.zeros(len(points), dtype=bool)
    for st in steps:
        inside = (cells == st.loser) & ~taken & np.all(points @ st.normals.T <= st.offsets, axis=1)
        out[inside] = st.gainer
        taken |= inside
    return out


def clear_teeth(model: InterfaceModel, tau: float) -> list[dict]:
    """Move the loser's teeth off its steps, in place: a tooth of pair (loser, gainer) owned by the loser
    whose footprint on Pi_AB meets a step's W would stand in the gainer's material on both sides (its base
    face against S blocks the motion).  Its side towards the step is pulled back (the far side stays) until
    the footprint is 0.25 tau clear of the step plane; a tooth left narrower than tau / 2 is dropped (the
    verification then judges whether the rest still locks the motion).  Returns what was changed."""
    log = []
    for st in model.steps:
        m, s = st.normals[0], st.offsets[0]  # the step plane (outward normal m, towards the loser's bulk)
        for pair in model.pairs:
            if {pair.i, pair.j} != {st.loser, st.gainer}:
                continue
            kept = []
            for t in pair.teeth:
                corners = _footprint(pair.normal, t)
                outside = np.any(np.all(corners @ st.normals.T > st.offsets, axis=0))
                if t.owner != st.loser or outside:
                    kept.append(t)
                    continue
                v = np.cross(pair.normal, t.axis_u)
                axes = [(t.axis_u, "half_u"), (v, "half_v")]
                axis, name = max(axes, key=lambda a: abs(float(a[0] @ m)))
                lack = s + 0.25 * tau - float((corners @ m).min())
                length = lack / abs(float(axis @ m))
                half = getattr(t, name) - 0.5 * length
                if half < 0.25 * tau:
                    log.append({"pair": [pair.i + 1, pair.j + 1], "tooth": t.center.tolist(), "action": "dropped"})
                    continue
                setattr(t, name, half)
                t.center = t.center + 0.5 * length * np.sign(float(axis @ m)) * axis
                log.append(
                    {"pair": [pair.i + 1, pair.j + 1], "tooth": t.center.tolist(), "action": f"{name} {half:.4g}"}
                )
                kept.append(t)
            pair.teeth = kept
    return log


def _footprint(normal: np.ndarray, tooth) -> np.ndarray:
    """The 4 corners (mm) of a tooth's rectangle on its pair's plane."""
    v = np.cross(normal, tooth.axis_u)
    return np.array(
        [tooth.center + a * tooth.half_u * tooth.axis_u + b * tooth.half_v * v for a in (-1, 1) for b in (-1, 1)]
    )
