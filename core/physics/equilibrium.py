"""Static equilibrium of the free parts under gravity: LPs over contact forces (HiGHS through SciPy).

Each contact point c between bodies i and j carries a force f_c = lambda_c n_c + tau_1 e1_c + tau_2 e2_c on
body i (and -f_c on body j), with lambda_c >= 0 (compression only).  For every free body the six rows
sum_c [f_c; (r_c - x_k) x f_c / L] balance its weight [m_k up; 0] (moments about its centroid x_k, scaled
by the model length L).  Forces are divided by the total weight W of the free parts.

Coulomb friction |tau_c| <= mu lambda_c is a second-order cone.  It is replaced by tangent planes
cos(phi) tau_1 + sin(phi) tau_2 <= mu lambda (an outer polygon), refined by cutting planes: a solution
whose tangential force leaves the true cone by more than CUT_TOL gets planes at its own angle and 4 degrees
either side, until none does.  So "infeasible" is exact (the outer polygon contains the cone), and "feasible" holds in the true cone
with mu (1 + CUT_TOL).  mu* is bracketed by bisection to MU_RTOL.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from core.physics.setting import Setting

CUT_TOL = 3e-3  # a tangential force within (1 + CUT_TOL) mu lambda counts as inside the cone
CUT_ABS = 1e-6  # ... or within this much of W (HiGHS keeps rows feasible to ~1e-7 absolute)
MU_RTOL = 4e-3  # bisection stops when hi / lo <= 1 + MU_RTOL (with CUT_TOL: mu* within 1 %)
MU_CAP = 1e4  # mu above this is reported as "no friction makes it hold"
INITIAL_CUTS = 16  # planes per contact before refinement (a 16-gon around the cone)
MAX_CUT_ROUNDS = 100
CUT_FAN = np.radians([0.0, -4.0, 4.0])  # planes added per violation: at its angle and either side
FORCE_TOL = 1e-7  # a contact carries force when lambda > FORCE_TOL W


class EquilibriumError(RuntimeError):
    """HiGHS returned neither an optimum nor a proof of infeasibility."""


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal tangent basis (e1, e2) per normal."""
    helper = np.where(np.abs(n[:, [0]]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    return e1, np.cross(n, e1)


@dataclass
class ForceSystem:
    """Equilibrium rows of the contacts `index` (into setting.contacts): A_n lambda + A_1 tau_1 + A_2 tau_2 = rhs."""

    setting: Setting
    index: np.ndarray
    a_n: sp.csr_matrix
    a_1: sp.csr_matrix
    a_2: sp.csr_matrix
    rhs: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    cuts: list[np.ndarray] = field(default_factory=list)  # angles of the planes, one array per contact

    @property
    def m(self) -> int:
        return len(self.index)


def _columns(setting: Setting, index: np.ndarray, vectors: np.ndarray) -> sp.csr_matrix:
    """(6F x m) wrench columns of unit forces `vectors` (m, 3) acting at the contacts `index`."""
    pc = setting.contacts
    f = setting.n_free
    rows, cols, vals = [], [], []
    cent = setting.centroid[setting.free]
    for sign, body in ((1.0, pc.part_i[index]), (-1.0, pc.part_j[index])):
        sel = np.flatnonzero(body < f)
        if not len(sel):
            continue
        b = body[sel]
        vec = sign * vectors[sel]
        mom = np.cross(pc.positions[index][sel] - cent[b], vec) / setting.length
        wrench = np.hstack([vec, mom])
        for d in range(6):
            rows.append(6 * b + d)
            cols.append(sel)
            vals.append(wrench[:, d])
    if not rows:
        return sp.csr_matrix((6 * f, len(index)))
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(6 * f, len(index))
    )


def weight_rhs(setting: Setting, up: np.ndarray) -> np.ndarray:
    """The wrench the contacts must supply: each free part's weight [m_k up / W; 0]."""
    rhs = np.zeros(6 * setting.n_free)
    for b, part in enumerate(setting.free):
        rhs[6 * b : 6 * b + 3] = setting.mass[part] * up / setting.weight
    return rhs


def force_system(setting: Setting, index=None) -> ForceSystem:
    """The equilibrium rows over the contacts `index` (default all)."""
    pc = setting.contacts
    index = np.arange(len(pc)) if index is None else np.asarray(index, dtype=int)
    n = pc.normals[index]
    e1, e2 = _tangents(n) if len(index) else (np.zeros((0, 3)), np.zeros((0, 3)))
    rhs = weight_rhs(setting, setting.up)
    angles = np.linspace(0.0, 2 * np.pi, INITIAL_CUTS, endpoint=False)
    return ForceSystem(
        setting,
        index,
        _columns(setting, index, n),
        _columns(setting, index, e1),
        _columns(setting, index, e2),
        rhs,
        e1,
        e2,
        [angles.copy() for _ in range(len(index))],
    )


def _solve(c, a_eq, b_eq, a_ub=None, b_ub=None, bounds=None):
    res = linprog(c, A_eq=a_eq, b_eq=b_eq, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs-ds")
    if res.status == 4:  # numerical trouble: once more without presolve
        res = linprog(
            c, A_eq=a_eq, b_eq=b_eq, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs-ds", options={"presolve": False}
        )
    if res.status == 4:  # still unknown (HiGHS status 15 on near-degenerate contact sets): interior point
        res = linprog(c, A_eq=a_eq, b_eq=b_eq, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs-ipm")
    if res.status == 2:
        return None
    if res.status != 0 or res.x is None:
        raise EquilibriumError(f"equilibrium LP failed: {res.message}")
    return res.x


@dataclass
class Forces:
    """One equilibrium: per contact of the system, normal and tangential force (units of W)."""

    normal: np.ndarray
    tangential: np.ndarray  # (m, 3) world vectors

    def carrying(self) -> np.ndarray:
        return self.normal > FORCE_TOL


def frictionless(system: ForceSystem, rhs: np.ndarray | None = None) -> Forces | None:
    """An equilibrium with normal forces only (least total force), or None when none exists.
    rhs: another load (default the weight under the setting's up)."""
    m = system.m
    if m == 0:
        return None
    x = _solve(np.ones(m), system.a_n, system.rhs if rhs is None else rhs, bounds=[(0, None)] * m)
    return None if x is None else Forces(x, np.zeros((m, 3)))


def _cut_rows(system: ForceSystem, mu: float) -> sp.csr_matrix:
    m = system.m
    counts = np.array([len(a) for a in system.cuts])
    ang = np.concatenate(system.cuts)
    owner = np.repeat(np.arange(m), counts)
    r = np.arange(len(ang))
    rows = np.concatenate([r, r, r])
    cols = np.concatenate([owner, m + owner, 2 * m + owner])
    vals = np.concatenate([np.full(len(ang), -mu), np.cos(ang), np.sin(ang)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(len(ang), 3 * m))


def with_friction(system: ForceSystem, mu: float | None) -> Forces | None:
    """An equilibrium with |tau| <= mu lambda (to CUT_TOL), least total normal force; None when none exists.

    mu = None: unlimited friction (tangential forces free), the test for "no mu makes it hold"."""
    m = system.m
    if m == 0:
        return None
    a_eq = sp.hstack([system.a_n, system.a_1, system.a_2]).tocsr()
    c = np.concatenate([np.ones(m), np.zeros(2 * m)])
    bounds = [(0, None)] * m + [(None, None)] * (2 * m)
    for _ in range(MAX_CUT_ROUNDS):
        a_ub = None if mu is None else _cut_rows(system, mu)
        b_ub = None if mu is None else np.zeros(a_ub.shape[0])
        x = _solve(c, a_eq, system.rhs, a_ub, b_ub, bounds)
        if x is None:
            return None
        lam, t1, t2 = x[:m], x[m : 2 * m], x[2 * m :]
        if mu is not None:
            mag = np.hypot(t1, t2)
            out = np.flatnonzero(mag > mu * lam * (1 + CUT_TOL) + CUT_ABS)
            if len(out):
                for k in out:  # a fan of planes: the next solution cannot just slide to a neighbouring angle
                    system.cuts[k] = np.append(system.cuts[k], np.arctan2(t2[k], t1[k]) + CUT_FAN)
                continue
        return Forces(lam, t1[:, None] * system.e1 + t2[:, None] * system.e2)
    raise EquilibriumError(f"friction cone refinement did not converge in {MAX_CUT_ROUNDS} rounds at mu={mu}")


@dataclass
class MinFriction:
    """mu* bracketed: infeasible at `lower`, feasible in the true cone at `value` (None: no mu holds)."""

    value: float | None
    lower: float
    forces: Forces | None
    n_lps: int


def min_friction(system: ForceSystem) -> MinFriction:
    """The smallest Coulomb coefficient at which `system` has an equilibrium, within 1 %."""
    n = 1
    f0 = frictionless(system)
    if f0 is not None:
        return MinFriction(0.0, 0.0, f0, n)
    n += 1
    if with_friction(system, None) is None:
        return MinFriction(None, MU_CAP, None, n)
    lo, hi, best = 0.0, 1.0, None
    while True:  # find a feasible upper end
        n += 1
        best = with_friction(system, hi)
        if best is not None:
            break
        lo, hi = hi, hi * 4
        if hi > MU_CAP:
            return MinFriction(None, lo, None, n)
    if lo == 0.0:  # feasible at 1: find an infeasible lower end
        lo = hi / 4
        while True:
            n += 1
            f = with_friction(system, lo)
            if f is None:
                break
            hi, best, lo = lo, f, lo / 4
            if lo < 1e-6:  # holds with mu < 1e-6: frictionless up to round-off
                return MinFriction(hi * (1 + CUT_TOL), 0.0, best, n)
    while hi > lo * (1 + MU_RTOL):
        mid = float(np.sqrt(lo * hi))
        n += 1
        f = with_friction(system, mid)
        if f is None:
            lo = mid
        else:
            hi, best = mid, f
    return MinFriction(hi * (1 + CUT_TOL), lo, best, n)
