"""Play from clearance: how far each part can wobble with all the others held, to first order.

For part p with small twist (t, w) about its centroid x_p, each contact point r of p with normal n (pointing
into p) may close by at most its gap g: n . (t + w x (r - x_p)) >= -g.  The largest rotation is
max |w| over that polytope and the largest translation max |t| without turning (w = 0), with the part's
disassembly direction d projected out (sliding out along d is the motion, not play).  Both are maxima of a norm over a polytope,
found by support LPs: the six axis directions, the direction that combines the axis maxima, then
e <- w / |w| while the value grows (each step cannot decrease it).  Each search (a part's rotation or
translation) keeps one warm-started model of its polytope (core.physics.small_lp); a box of FREE_BOX model
lengths bounds it, and a value on the box means the gaps do not bound that motion at first order (the part lifts
off, or nothing holds it): reported as unbounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from core.physics.setting import Setting
from core.physics.small_lp import Polytope

REFINE_STEPS = 3
FREE_BOX = 1e3  # |t| and |w| L are boxed at FREE_BOX * L: beyond first order, i.e. unbounded
UNBOUNDED = np.inf


@dataclass
class PartPlay:
    """Play of one part: rotation (deg) overall and about the world x, y, z axes; translation (mm) across d."""

    part: int
    rotation_deg: float
    rotation_axis: np.ndarray
    rotation_about_xyz_deg: np.ndarray
    translation_mm: float
    translation_dir: np.ndarray

    def to_dict(self) -> dict:
        def num(v):
            return None if not np.isfinite(v) else float(v)

        return {
            "part": self.part + 1,
            "rotation_deg": num(self.rotation_deg),
            "rotation_axis": [float(x) for x in self.rotation_axis],
            "rotation_about_xyz_deg": [num(v) for v in self.rotation_about_xyz_deg],
            "translation_mm": num(self.translation_mm),
            "translation_dir": [float(x) for x in self.translation_dir],
        }


def _part_rows(setting: Setting, part: int) -> tuple[np.ndarray, np.ndarray]:
    """Gap rows of one part over y = (t, w L): A y >= -g."""
    pc = setting.contacts
    x = setting.centroid[part]
    side = np.where(setting.part_i == part, 1.0, np.where(setting.part_j == part, -1.0, 0.0))
    sel = np.flatnonzero(side != 0)
    n = pc.normals[sel] * side[sel, None]
    r = (pc.positions[sel] - x) / setting.length
    return np.hstack([n, np.cross(r, n)]), setting.gap[sel]


def _supports(searches: list["_Search"], objectives: list[np.ndarray], box: float) -> list[np.ndarray]:
    """max c_q . y_q s.t. A_q y_q >= -g_q, |y_q| <= box, for every search q: the maximisers.  Each search keeps
    one warm-started model of its polytope (core.physics.small_lp)."""
    out = []
    for s, c in zip(searches, objectives):
        if s.polytope is None:
            bounds = np.full((6, 2), [-box, box])
            if s.block.start == 0:  # a translation is measured without turning: w = 0
                bounds[3:] = 0.0
            s.polytope = Polytope(s.rows[0], -s.rows[1], bounds)
        out.append(s.polytope.support(c))
    return out


@dataclass
class _Search:
    """One norm maximisation: part rows, the block of y it measures and the subspace basis (rows)."""

    rows: tuple[np.ndarray, np.ndarray]
    block: slice
    basis: np.ndarray
    best: float = 0.0
    best_dir: np.ndarray | None = None
    per_axis: np.ndarray | None = None
    polytope: Polytope | None = None

    def objective(self, e: np.ndarray) -> np.ndarray:
        c = np.zeros(6)
        c[self.block] = e
        return c

    def value(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        v = self.basis.T @ (self.basis @ y[self.block])
        return float(np.linalg.norm(v)), v


def _run(searches: list[_Search], box: float) -> None:
    """Axis LPs, then the combined direction, then refinement, for all searches together."""
    axis_obj = [(s, k, sign) for s in searches for k in range(len(s.basis)) for sign in (1.0, -1.0)]
    ys = _supports([s for s, _, _ in axis_obj], [s.objective(sign * s.basis[k]) for s, k, sign in axis_obj], box)
    signed: dict[int, np.ndarray] = {}
    for s in searches:
        s.per_axis = np.zeros(len(s.basis))
        signed[id(s)] = np.zeros(len(s.basis))
    for (s, k, sign), y in zip(axis_obj, ys):
        val = float(sign * s.basis[k] @ y[s.block])
        if val > s.per_axis[k]:
            s.per_axis[k] = val
            signed[id(s)][k] = sign * val
        if val > s.best:
            s.best, s.best_dir = val, sign * s.basis[k]
    live = [s for s in searches if s.best > 0]
    combined = [s for s in live if np.count_nonzero(signed[id(s)]) > 1]
    trial = [(s, signed[id(s)] @ s.basis / np.linalg.norm(signed[id(s)])) for s in combined]
    for step in range(REFINE_STEPS + 1):
        if not trial:
            break
        ys = _supports([s for s, _ in trial], [s.objective(e) for s, e in trial], box)
        nxt = []
        for (s, _), y in zip(trial, ys):
            val, v = s.value(y)
            if val > s.best * (1 + 1e-9):
                s.best, s.best_dir = val, v / val
                nxt.append((s, s.best_dir))
        # after the combined directions, every live search refines from its best direction
        trial = nxt if step else [(s, s.best_dir) for s in live]


def play(setting: Setting, directions: dict[int, np.ndarray | None]) -> list[PartPlay]:
    """Play of every free part with all others and the support held (gaps from setting.gap).

    directions: part -> its disassembly direction (None: unknown, translation measured in all directions)."""
    box = FREE_BOX * setting.length
    out: list[PartPlay] = []
    jobs = []
    for p in setting.free.tolist():
        rows = _part_rows(setting, p)
        d = directions.get(p)
        if d is not None and np.linalg.norm(d) > 1e-12:
            q, _ = np.linalg.qr(np.column_stack([d / np.linalg.norm(d), np.eye(3)]))
            across = q[:, 1:3].T
        else:
            across = np.eye(3)
        jobs.append((p, _Search(rows, slice(3, 6), np.eye(3)), _Search(rows, slice(0, 3), across)))
    with_rows = [s for _, r, t in jobs for s in (r, t) if len(s.rows[0])]
    if with_rows:
        _run(with_rows, box)
    limit = 0.99 * box
    for p, rot, tr in jobs:
        if not len(rot.rows[0]):
            out.append(PartPlay(p, UNBOUNDED, np.zeros(3), np.full(3, UNBOUNDED), UNBOUNDED, np.zeros(3)))
            continue
        scale = setting.length  # the rotation variables are w L

        def bound(v: float) -> float:
            return UNBOUNDED if v >= limit else v

        about = np.array([bound(v) for v in rot.per_axis])
        axis = rot.best_dir if rot.best_dir is not None else np.zeros(3)
        out.append(
            PartPlay(
                p,
                float(np.degrees(bound(rot.best) / scale)),
                axis,
                np.degrees(about / scale),
                bound(tr.best),
                tr.best_dir if tr.best_dir is not None else np.zeros(3),
            )
        )
    return out
