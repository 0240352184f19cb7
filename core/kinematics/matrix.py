"""The contact matrix B of paper Section 3, built so its verdicts do not depend on units or placement.

Each part k has a twist Y_k = (t_k, L * w_k): t_k is the velocity of the reference point c and
w_k the angular velocity; scaling the rotational columns by the characteristic length L
makes all columns dimensionless alike.  A contact at r with normal n (from part j into part i)
gives the row  n . [(t_i - t_j) + (w_i - w_j) x (r - c)] >= 0,  i.e. the coefficients
(n, rho x n) for part i and their negatives for part j, with rho = (r - c) / L.
The fixed part's columns are dropped (its twist is zero).  Rows are normalised to unit length
so tolerances on B.Y are relative.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.kinematics.contact_set import PointContacts


@dataclass
class ContactMatrix:
    """B with unit rows (m x 6(K-1)) and what is needed to read its motions back in world terms."""

    rows: np.ndarray
    n_parts: int
    fixed_part: int
    reference: np.ndarray
    length: float
    part_i: np.ndarray
    part_j: np.ndarray

    @property
    def n_columns(self) -> int:
        return self.rows.shape[1]

    def moving_parts(self) -> list[int]:
        return [k for k in range(self.n_parts) if k != self.fixed_part]

    def twists(self, y: np.ndarray) -> np.ndarray:
        """(K, 6) conditioned twists of all parts from a column vector (fixed part: zeros)."""
        out = np.zeros((self.n_parts, 6))
        for col, k in enumerate(self.moving_parts()):
            out[k] = y[6 * col : 6 * col + 6]
        return out

    def vector(self, twists: np.ndarray) -> np.ndarray:
        """Column vector from (K, 6) conditioned twists, taken relative to the fixed part."""
        rel = np.asarray(twists, dtype=float) - np.asarray(twists, dtype=float)[self.fixed_part]
        return np.concatenate([rel[k] for k in self.moving_parts()])

    def world_twists(self, y: np.ndarray) -> np.ndarray:
        """(K, 6) twists [t, w] in world terms: a point x of part k moves with t_k + w_k x x."""
        cond = self.twists(y)
        w = cond[:, 3:] / self.length
        t = cond[:, :3] - np.cross(w, self.reference)
        return np.hstack([t, w])

    def conditioned_from_translations(self, translations: np.ndarray) -> np.ndarray:
        """Column vector of the motion in which part k translates by translations[k] (no rotation)."""
        tw = np.zeros((self.n_parts, 6))
        tw[:, :3] = np.asarray(translations, dtype=float)
        return self.vector(tw)


def contact_matrix(
    contacts: PointContacts, n_parts: int, fixed_part: int | None = None, reference=None, length: float | None = None
) -> ContactMatrix:
    """Build B from point contacts.

    reference: the point c (mm); default the centroid of the contact points.
    length:    L (mm); default the RMS distance of the contact points from c.
    fixed_part: the part held still; default the last one.
    """
    if n_parts < 2:
        raise ValueError("a contact matrix needs at least 2 parts")
    fixed = n_parts - 1 if fixed_part is None else int(fixed_part)
    pos = contacts.positions
    if reference is not None:
        c = np.asarray(reference, dtype=float).reshape(3)
    else:  # no contacts (parts apart): any reference point will do, and an empty mean only warns
        c = pos.mean(axis=0) if len(pos) else np.zeros(3)
    if length is None:
        length = float(np.sqrt(np.mean(np.sum((pos - c) ** 2, axis=1)))) if len(pos) else 1.0
        if length <= 0:
            length = 1.0
    if np.any(contacts.part_i >= n_parts) or np.any(contacts.part_j >= n_parts):
        raise ValueError("a contact names a part index beyond the number of parts")
    col_of = {k: idx for idx, k in enumerate(k for k in range(n_parts) if k != fixed)}
    m = len(contacts)
    rows = np.zeros((m, 6 * (n_parts - 1)))
    rho = (pos - c) / length
    coeff = np.hstack([contacts.normals, np.cross(rho, contacts.normals)])
    for sign, parts in ((1.0, contacts.part_i), (-1.0, contacts.part_j)):
        for k, col in col_of.items():
            sel = parts == k
            rows[sel, 6 * col : 6 * col + 6] += sign * coeff[sel]
    norms = np.linalg.norm(rows, axis=1)
    norms[norms == 0] = 1.0
    return ContactMatrix(
        rows / norms[:, None], n_parts, fixed, c, float(length), contacts.part_i.copy(), contacts.part_j.copy()
    )
