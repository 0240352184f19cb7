"""What the stability stages need from the parts' B-rep, computed once per assembly.

Volumes, centroids and the bounding box come from OCCT's mass properties; the surface point clouds (the
tessellation nodes, which include every B-rep vertex) are made on first use, at one deflection, and shared by
the floor detection and the choice of the lowest part.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CLOUD_REL_DEFLECTION = 1e-3  # tessellation deflection as a fraction of the assembly's bbox diagonal


@dataclass
class PartGeometry:
    """solids: the K parts; volumes: (K,) mm^3; centroids: (K, 3) mm; length: bbox diagonal of all parts (mm)."""

    solids: list
    volumes: np.ndarray
    centroids: np.ndarray
    length: float
    _clouds: list[np.ndarray] | None = field(default=None, repr=False)

    @classmethod
    def of(cls, solids) -> "PartGeometry":
        from build123d import CenterOf

        solids = list(solids)
        lo = np.min([tuple(s.bounding_box().min) for s in solids], axis=0)
        hi = np.max([tuple(s.bounding_box().max) for s in solids], axis=0)
        return cls(solids, np.array([s.volume for s in solids]),
                   np.array([tuple(s.center(CenterOf.MASS)) for s in solids]), float(np.linalg.norm(hi - lo)))

    def clouds(self) -> list[np.ndarray]:
        """Per part: (n, 3) tessellation nodes at CLOUD_REL_DEFLECTION * length (mm)."""
        if self._clouds is None:
            from core.realize.motion_check import triangulate

            self._clouds = [triangulate(s, CLOUD_REL_DEFLECTION * self.length)[0] for s in self.solids]
        return self._clouds
