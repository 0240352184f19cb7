"""Linear programs on a contact matrix with unit rows (HiGHS dual simplex through SciPy).

* `max_opening`: the optimum of the deadlock LP of paper Eq. 4 (max sum(t) s.t. B.Y >= t,
  0 <= t <= 1): the set of rows that some motion opens, and one motion opening all of them (a
  point of the relative interior of the motion cone; the other rows are its implicit equalities).
  `slack` lets each row be penetrated by 1e-8 of an opening of 1: it absorbs walls tilted by
  round-off (STEP write/read tilts planes by ~1e-10), which make the exact LP report deadlock.
* `gordan_certificate`: an LP-independent proof of deadlock: lambda >= 1 with B^T lambda = 0.
  With full column rank, {Y : B.Y >= 0} = {0} exactly when such a lambda exists (Gordan/Stiemke).
* `sliding_lock_test`: the validity test of the kinematic search on sliding rows (docs/design.md section 8,
  "Measured facts the code relies on").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

SLACK = 1e-8  # allowed penetration per row, relative to an opening of 1
LAMBDA_BOUND = 1e6  # certificates need 1 <= lambda <= this: bounded LPs end cleanly, and a larger
# spread would prove nothing useful (openings up to slack * |lambda|_1)
RANK_RTOL = 1e-6  # singular values below RANK_RTOL * sigma_max count as zero
OPEN_THRESHOLD = 1e-5  # a row with b.Y >= this (rows unit, B.Y <= 1) is opened by the motion


class LPFailure(RuntimeError):
    """HiGHS returned no usable answer."""


def _linprog(c, retry_infeasible: bool = False, **problem):
    """HiGHS dual simplex (its interior-point method once called a valid design infeasible).

    HiGHS sometimes ends with status "unknown", or with "infeasible" from presolve on problems
    that are feasible (seen on a three-part teeth assembly): those are solved once more without
    presolve before the answer is trusted.
    """
    res = linprog(c, method="highs-ds", **problem)
    if res.status == 4 or (res.status == 2 and retry_infeasible) or (res.status == 0 and res.x is None):
        res = linprog(c, method="highs-ds", options={"presolve": False}, **problem)
    return res


@dataclass
class OpeningResult:
    value: float  # sum of t
    y: np.ndarray  # the motion (columns of B)
    t: np.ndarray  # per-row opening, 0..1
    opened: np.ndarray  # bool per row: t >= OPEN_THRESHOLD


def max_opening(rows: np.ndarray, slack: float = SLACK) -> OpeningResult:
    """Find a motion that opens every row any motion can open (the optimum of paper Eq. 4).

    Eq. 4 as written has one variable t per row; with 10^4 rows that LP takes tens of seconds.
    The same set is found by a few LPs in the n motion variables only (docs/design.md section 8,
    "Measured facts": "max (sum of rows) . Y s.t. 0 <= B Y <= 1", with a box on Y instead of the cap): each round maximises the
    total opening of the rows not yet opened, keeping every row >= -slack; rows it opens join the
    opened set; it stops when a round opens nothing.  The motions of the rounds are combined with weights that keep earlier rows
    open, so the result opens all of them at once (a point of the relative interior).
    `t` is each row's opening b.Y scaled so the largest is 1.
    """
    m, n = rows.shape
    opened = np.zeros(m, dtype=bool)
    y_acc = np.zeros(n)
    if m == 0:
        return OpeningResult(0.0, y_acc, np.zeros(0), opened)
    while True:
        rest = ~opened
        c = -rows[rest].sum(axis=0)
        # -B Y <= slack for every row; the box |Y| <= 1 bounds the objective (half the rows of a
        # cap B Y <= 1, so about twice as fast)
        # Y = 0 is always feasible: "infeasible" can only be a solver failure
        res = _linprog(c, retry_infeasible=True, A_ub=-rows, b_ub=np.full(m, slack), bounds=[(-1.0, 1.0)] * n)
        if res.status != 0 or res.x is None:
            raise LPFailure(f"deadlock LP failed: {res.message}")
        y_new = res.x
        s_new = rows @ y_new
        newly = rest & (s_new >= OPEN_THRESHOLD)
        if not newly.any():
            break
        if opened.any():
            s_acc = rows[opened] @ y_acc
            hurt = s_new[opened] < 0
            delta = min(1.0, float(np.min(0.5 * s_acc[hurt] / -s_new[opened][hurt]))) if hurt.any() else 1.0
            y_acc = y_acc + delta * y_new
        else:
            y_acc = y_new
        opened |= newly
        opened |= (rows @ y_acc) >= OPEN_THRESHOLD * np.max(rows @ y_acc)
    s = rows @ y_acc
    t = np.clip(s / s.max(), 0.0, 1.0) if opened.any() else np.zeros(m)
    return OpeningResult(float(t.sum()), y_acc, t, opened)


def singular_values(rows: np.ndarray) -> np.ndarray:
    if rows.size == 0:
        return np.zeros(0)
    return np.linalg.svd(rows, compute_uv=False)


def numerical_rank(rows: np.ndarray) -> int:
    s = singular_values(rows)
    if s.size == 0 or s[0] == 0:
        return 0
    return int(np.sum(s > RANK_RTOL * s[0]))


def null_space(rows: np.ndarray, n: int) -> np.ndarray:
    """Orthonormal basis (n x d) of the numerical null space of rows (m x n)."""
    if rows.shape[0] == 0:
        return np.eye(n)
    _, s, vt = np.linalg.svd(rows, full_matrices=rows.shape[0] < n)
    rank = int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    return vt[rank:].T


def orthogonal_complement(y: np.ndarray) -> np.ndarray:
    """Orthonormal basis E (n x n-1) of the plane perpendicular to y."""
    y = y / np.linalg.norm(y)
    q, _ = np.linalg.qr(np.column_stack([y, np.eye(len(y))]))
    return q[:, 1 : len(y)]


@dataclass
class GordanCertificate:
    found: bool
    weights: np.ndarray  # lambda >= 1, one per row (empty when not found)
    residual: float  # |B^T lambda|_1 / |lambda|_1

    @property
    def opening_bound(self) -> float:
        """|lambda|_1: if B.Y >= -eps on every row, no row opens by more than eps * |lambda|_1."""
        return float(self.weights.sum()) if self.found else float("inf")


def gordan_certificate(rows: np.ndarray, tol: float = 1e-9) -> GordanCertificate:
    """Find lambda >= 1 with |B^T lambda| <= tol |lambda|_1 (per column), with the smallest |lambda|_1.

    The smallest |lambda|_1 gives the tightest bound on how far round-off slack can open a row.
    """
    m, n = rows.shape
    if m == 0:
        return GordanCertificate(False, np.zeros(0), float("inf"))
    ones = np.ones((n, m))
    a_ub = np.vstack([rows.T - tol * ones, -rows.T - tol * ones])
    res = _linprog(np.ones(m), retry_infeasible=True, A_ub=a_ub, b_ub=np.zeros(2 * n), bounds=[(1.0, LAMBDA_BOUND)] * m)
    if res.status == 2:
        return GordanCertificate(False, np.zeros(0), float("inf"))
    if res.status != 0 or res.x is None:
        raise LPFailure(f"certificate LP failed: {res.message}")
    lam = res.x
    return GordanCertificate(True, lam, float(np.abs(rows.T @ lam).sum() / lam.sum()))


def sliding_lock_test(sliding_rows: np.ndarray) -> tuple[bool, float]:
    """Do sliding rows (unit, with the target motion in their null space) lock every deviation?

    Valid iff rank = ncols - 1 (only the target motion is free) and some y >= 1 has
    B_s^T y = 0 (then no deviation can open a sliding row either).  Returns (valid, sigma ratio),
    the ratio sigma_{n-1} / sigma_1 being a robustness margin (0 when rank-deficient).
    """
    m, n = sliding_rows.shape
    if m < n:
        return False, 0.0
    s = singular_values(sliding_rows)
    ratio = float(s[n - 2] / s[0]) if n >= 2 and s[0] > 0 else 0.0
    if ratio <= RANK_RTOL:
        return False, ratio
    res = _linprog(np.zeros(m), A_eq=sliding_rows.T, b_eq=np.zeros(n), bounds=[(1.0, LAMBDA_BOUND)] * m)
    return res.status == 0, ratio
