"""Point contacts: the plain data that every kinematic test starts from.

A point contact between parts i and j sits at position r with unit normal n that
points from part j into part i (it is the outward normal of part j's face there).
Moving part i along +n relative to part j opens the contact; along -n it collides.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class PointContacts:
    """A set of m point contacts.

    positions: (m, 3) contact points, model units (mm).
    normals:   (m, 3) unit normals, pointing from part_j into part_i.
    part_i, part_j: (m,) part indices, part_i != part_j.
    region:    (m,) index of the planar contact region each point came from
               (several points per region: the convex-hull vertices of the overlap).
    """

    positions: np.ndarray
    normals: np.ndarray
    part_i: np.ndarray
    part_j: np.ndarray
    region: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        self.normals = np.asarray(self.normals, dtype=float).reshape(-1, 3)
        self.part_i = np.asarray(self.part_i, dtype=int).reshape(-1)
        self.part_j = np.asarray(self.part_j, dtype=int).reshape(-1)
        m = len(self.positions)
        if self.region is None:
            self.region = np.arange(m)
        self.region = np.asarray(self.region, dtype=int).reshape(-1)
        if not (len(self.normals) == len(self.part_i) == len(self.part_j) == len(self.region) == m):
            raise ValueError(
                "point contacts: positions, normals, part_i, part_j and region must have one row per contact"
            )
        if m and np.any(self.part_i == self.part_j):
            raise ValueError("point contacts: a contact must join two different parts (part_i == part_j found)")
        if not np.all(np.isfinite(self.positions)) or not np.all(np.isfinite(self.normals)):
            raise ValueError("point contacts: positions and normals must be finite numbers")
        if m:
            lengths = np.linalg.norm(self.normals, axis=1)
            if np.any(lengths < 1e-12):
                raise ValueError("point contacts: a contact normal has zero length")
            self.normals = self.normals / lengths[:, None]

    def __len__(self) -> int:
        return len(self.positions)

    @staticmethod
    def concatenate(sets: list["PointContacts"]) -> "PointContacts":
        """Join several contact sets, keeping region indices distinct."""
        sets = [s for s in sets if len(s)]
        if not sets:
            return PointContacts(np.zeros((0, 3)), np.zeros((0, 3)), [], [], [])
        regions, offset = [], 0
        for s in sets:
            regions.append(s.region + offset)
            offset += int(s.region.max()) + 1
        return PointContacts(
            np.vstack([s.positions for s in sets]),
            np.vstack([s.normals for s in sets]),
            np.concatenate([s.part_i for s in sets]),
            np.concatenate([s.part_j for s in sets]),
            np.concatenate(regions),
        )

    def transformed(self, rotation: np.ndarray, translation=(0.0, 0.0, 0.0), scale: float = 1.0) -> "PointContacts":
        """The same contacts after x -> scale * R x + translation (for invariance tests)."""
        rot = np.asarray(rotation, dtype=float)
        return PointContacts(
            scale * self.positions @ rot.T + np.asarray(translation, dtype=float),
            self.normals @ rot.T,
            self.part_i.copy(),
            self.part_j.copy(),
            self.region.copy(),
        )
