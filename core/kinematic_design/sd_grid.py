"""The kinematic search's sampled signed distance: a regular grid over the shape's bounding box.

Used by the tooth growth (core.kinematic_design.grow) to judge many wall points quickly (an estimate,
`fast`), and by the tooth checks to skip the exact probe only where the grid's error bound already
decides (`decision`, `inside_with_margin`), so their answers are the exact probe's wherever its samples
are consistent (`lipschitz_cells`).  Lengths in mm; signed distance < 0 inside, > 0 outside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import map_coordinates

from core.model.shape_probe import ShapeProbe

SD_GRID_CELLS = 32  # cells per diagonal


@dataclass
class SignedDistanceGrid:
    """The probe's signed distance clipped at +-cap, sampled at the nodes lo + h * (i, j, k)."""

    probe: ShapeProbe
    lo: np.ndarray  # the grid's first node (mm): the bounding box's low corner less 2 h
    h: float  # node spacing (mm)
    n: np.ndarray  # nodes per axis
    cap: float  # the clip (mm): 3 h, above every margin the search asks (tau <= 2 % of the diagonal)
    values: np.ndarray  # (n0, n1, n2) sampled signed distances (mm)
    cell_ok: np.ndarray  # (n0-1, n1-1, n2-1) bool: lipschitz_cells of the samples

    @classmethod
    def sample(cls, probe: ShapeProbe, cells: int = SD_GRID_CELLS) -> SignedDistanceGrid:
        """Sample the capped signed distance of `probe` with `cells` cells per bounding-box diagonal."""
        lo, hi = probe.bbox
        h = probe.diagonal / cells
        lo = np.asarray(lo, float) - 2 * h
        n = np.ceil((np.asarray(hi, float) + 2 * h - lo) / h).astype(int) + 1
        axes = [lo[a] + h * np.arange(n[a]) for a in range(3)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        cap = 3 * h  # > every margin asked (tau <= 2 % of the diagonal < 3 h): see decision
        values = probe.signed_distance(pts, cap=cap).reshape(*n)
        grid = cls(probe, lo, h, n, cap, values, np.zeros((0, 0, 0), dtype=bool))
        grid.cell_ok = grid.lipschitz_cells()
        return grid

    def lipschitz_cells(self) -> np.ndarray:
        """(nx-1, ny-1, nz-1) bool: the cell's 12 edges change the sampled value by at most h.

        The error bound of fast_bounded assumes 1-Lipschitz samples.  A probe value can be off where
        its KD-tree candidates miss the nearest triangle, which shows as a jump larger than h between
        neighbours; cells touching one are left to the exact probe (measured: 4 of ~10^4 cells on the
        sphere and torus, 20 on the pumpkin; before the probe's pseudo-normal signs, dozens more on the
        teddy, pumpkin and vase, whose wrong signs this caught)."""
        tol = self.h * (1 + 1e-9)
        ex, ey, ez = (np.abs(np.diff(self.values, axis=k)) <= tol for k in range(3))  # edges along x, y, z
        n0, n1, n2 = np.asarray(self.values.shape) - 1
        ok = np.ones((n0, n1, n2), dtype=bool)
        for a in (0, 1):  # a cell has 4 parallel edges along each axis
            for b in (0, 1):
                ok &= ex[:, a : a + n1, b : b + n2] & ey[a : a + n0, :, b : b + n2] & ez[a : a + n0, b : b + n1, :]
        return ok

    def fast(self, pts: np.ndarray) -> np.ndarray:
        """Trilinear interpolation of the sampled signed distance (mm); outside the grid: +cap."""
        x, inside = self.coords(pts)
        return np.where(inside, map_coordinates(self.values, x.T, order=1, mode="nearest"), self.cap)

    def fast_bounded(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """fast and, per point, a bound (mm) on how far it is from the capped signed distance.

        Why the bound holds: the grid samples a 1-Lipschitz function (the signed distance clipped at
        +-cap), so the trilinear value at p is off by at most sum_i w_i |c_i - p| over the 8 cell
        corners c_i, which is <= sqrt(sum_i w_i |c_i - p|^2) = h sqrt(sum_a x_a (1 - x_a)) (Jensen; the
        trilinear weights are a product of Bernoulli laws in the fractional cell coordinates x_a): at most
        sqrt(3) / 2 h at a cell centre, 0 at the nodes.  The tighter the bound, the fewer points need the
        exact probe.  Cells whose samples break that assumption get an infinite bound (lipschitz_cells);
        points beyond the grid are >= 2 h outside the bounding box (bound h)."""
        x, inside = self.coords(pts)
        out = map_coordinates(self.values, x.T, order=1, mode="nearest")
        frac = x - np.floor(x)
        cell = np.clip(np.floor(x).astype(int), 0, np.asarray(self.cell_ok.shape) - 1)
        err = self.h * np.sqrt((frac * (1.0 - frac)).sum(axis=1))
        err[~self.cell_ok[cell[:, 0], cell[:, 1], cell[:, 2]]] = np.inf  # see lipschitz_cells
        return np.where(inside, out, self.cap), np.where(inside, err, self.h)

    def coords(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) points in the grid's index coordinates and whether each lies within the grid."""
        x = (np.asarray(pts, float).reshape(-1, 3) - self.lo) / self.h
        return x, np.all((x >= 0) & (x <= self.n - 1), axis=1)

    def decision(self, pts: np.ndarray, margin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(proven, unsure) masks for "probe.signed_distance(p) <= -margin" from the samples alone:
        proven where the trilinear value is below -margin by more than its error bound, unsure where it
        is within the bound (the rest is proven outside).  Clipping the grid at +-cap cannot fake either
        answer while margin < cap; larger margins are left unsure."""
        fast, err = self.fast_bounded(pts)
        decidable = margin < self.cap
        proven = decidable & (fast <= -margin - err)
        unsure = ~proven & (~decidable | (fast <= -margin + err))
        return proven, unsure

    def inside_with_margin(self, pts: np.ndarray, margin) -> np.ndarray:
        """Exactly probe.signed_distance(p) <= -margin, asking the exact probe only where the samples
        cannot decide (see decision)."""
        pts = np.asarray(pts, float).reshape(-1, 3)
        margin = np.broadcast_to(np.asarray(margin, float), (len(pts),))
        out, unsure = self.decision(pts, margin)
        idx = np.nonzero(unsure)[0]
        if len(idx):
            cap = max(2.0 * float(margin[idx].max()), 1e-12)
            out[idx] = self.probe.signed_distance(pts[idx], cap=cap) <= -margin[idx]
        return out
