"""Many small LPs over one polytope: max c . y s.t. A y >= lo, bounds on y, for a sequence of objectives c.

The play search asks each part's gap polytope (6 variables, a few hundred rows) for up to a dozen support
points.  Through scipy.optimize.linprog every call pays HiGHS presolve and SciPy's input checks again
(one block-diagonal LP of all parts took 0.5 s CPU on a 15-part design, most of it presolve); one highspy
model per polytope, whose objective alone changes between calls, restarts dual simplex from the last
optimal basis and takes a few pivots per objective.
"""

from __future__ import annotations

import highspy
import numpy as np


class SmallLPError(RuntimeError):
    """HiGHS ended without an optimum on a bounded, feasible support LP."""


class Polytope:
    """{y : rows y >= lower, lo_b <= y <= hi_b}; `support(c)` is a maximiser of c . y."""

    def __init__(self, rows: np.ndarray, lower: np.ndarray, bounds: np.ndarray) -> None:
        m, n = rows.shape
        self.n = n
        self._h = highspy.Highs()
        self._h.setOptionValue("output_flag", False)
        self._h.setOptionValue("presolve", "off")  # tiny dense LPs: presolve costs more than it saves
        self._h.setOptionValue("simplex_strategy", 1)  # dual simplex, as scipy's "highs-ds"
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = n, m
        lp.col_cost_ = np.zeros(n)
        lp.col_lower_, lp.col_upper_ = bounds[:, 0].astype(float), bounds[:, 1].astype(float)
        lp.row_lower_, lp.row_upper_ = lower.astype(float), np.full(m, highspy.kHighsInf)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
        lp.a_matrix_.start_ = np.arange(0, n * m + 1, n, dtype=np.int32)
        lp.a_matrix_.index_ = np.tile(np.arange(n, dtype=np.int32), m)
        lp.a_matrix_.value_ = np.ascontiguousarray(rows, dtype=float).ravel()
        lp.sense_ = highspy.ObjSense.kMaximize
        self._h.passModel(lp)
        self._cols = np.arange(n, dtype=np.int32)

    def support(self, c: np.ndarray) -> np.ndarray:
        self._h.changeColsCost(self.n, self._cols, np.asarray(c, dtype=float))
        self._h.run()
        status = self._h.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal:
            raise SmallLPError(f"support LP ended with {self._h.modelStatusToString(status)}")
        return np.array(self._h.getSolution().col_value)
