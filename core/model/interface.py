"""The interface model: plain data shared by kinematic design, realization and the workbench.

Geometry of the construction (docs/design.md sections 4.1 "Initialisation" and 4.2 "Interface model"):

* Parts have disassembly directions t_i.  Space is cut into cones
  F_i = {x : (t_i - t_j) . (x - C) >= 0 for all j} around the reference-sphere centre C.
* Neighbouring parts i < j meet on the cone plane Pi_ij = {x : n_ij . (x - C) = 0} with
  n_ij = (t_i - t_j) / |t_i - t_j|; F_i lies on the + side, F_j on the - side.
* A *tooth* is a convex prism over a rectangle lying in Pi_ij, swept from Pi_ij into the
  cone of the part that does not own it (owner i: along -n_ij into F_j; owner j: along +n_ij
  into F_i).  Its four side walls contain n_ij, so they slide under the relative motion
  t_i - t_j; its cap is parallel to Pi_ij and separates.  The side walls are the sliding
  faces that lock every deviation from the target motion.
* Part i's region is G_i = (F_i  union  teeth owned by i) minus teeth owned by its neighbours.

All lengths are in model units (millimetres by default).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


def _vec(v) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(3)


@dataclass
class ReferenceSphere:
    """The reference sphere: centre C (mm) and radius R (mm)."""

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        self.center = _vec(self.center)
        self.radius = float(self.radius)

    def to_dict(self) -> dict[str, Any]:
        return {"center": self.center.tolist(), "radius": self.radius}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "ReferenceSphere":
        return ReferenceSphere(d["center"], d["radius"])


@dataclass
class Tooth:
    """A prism over a rectangle in Pi_ij, swept into the non-owner's cone.

    center:  a point of Pi_ij, the rectangle's centre (mm).
    axis_u:  unit vector in Pi_ij along the rectangle's first side; axis_v = n_ij x axis_u.
    half_u, half_v: half side lengths along axis_u and axis_v (mm).
    depth:   how far the prism reaches from Pi_ij into the non-owner's cone (mm, > 0).
    owner:   the part that owns the tooth (the pair's i or j).
    """

    center: np.ndarray
    axis_u: np.ndarray
    half_u: float
    half_v: float
    depth: float
    owner: int

    def __post_init__(self) -> None:
        self.center = _vec(self.center)
        u = _vec(self.axis_u)
        self.axis_u = u / np.linalg.norm(u)
        self.half_u, self.half_v, self.depth = float(self.half_u), float(self.half_v), float(self.depth)
        self.owner = int(self.owner)

    def vertices(self, pair_normal: np.ndarray, owner_is_i: bool) -> np.ndarray:
        """The prism's 8 corners (mm): 4 on Pi_ij, then the 4 of the cap."""
        n = _vec(pair_normal)
        v = np.cross(n, self.axis_u)
        sweep = -n if owner_is_i else n
        base = np.array(
            [
                self.center + su * self.half_u * self.axis_u + sv * self.half_v * v
                for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))
            ]
        )
        return np.vstack([base, base + self.depth * sweep])

    def to_dict(self) -> dict[str, Any]:
        return {
            "center": self.center.tolist(),
            "axis_u": self.axis_u.tolist(),
            "half_u": self.half_u,
            "half_v": self.half_v,
            "depth": self.depth,
            "owner": self.owner,
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "Tooth":
        return Tooth(d["center"], d["axis_u"], d["half_u"], d["half_v"], d["depth"], d["owner"])


@dataclass
class PairInterface:
    """The interface between neighbouring parts i < j: the cone plane and its teeth."""

    i: int
    j: int
    normal: np.ndarray
    teeth: list[Tooth] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.i, self.j = int(self.i), int(self.j)
        n = _vec(self.normal)
        self.normal = n / np.linalg.norm(n)

    def tooth_vertices(self, tooth: Tooth) -> np.ndarray:
        return tooth.vertices(self.normal, tooth.owner == self.i)

    def to_dict(self) -> dict[str, Any]:
        return {"i": self.i, "j": self.j, "normal": self.normal.tolist(), "teeth": [t.to_dict() for t in self.teeth]}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "PairInterface":
        return PairInterface(d["i"], d["j"], d["normal"], [Tooth.from_dict(t) for t in d.get("teeth", [])])


@dataclass
class SeparatingStep:
    """Material of part `loser` inside the convex wedge W = {x : normals[k].x <= offsets[k]} (mm) goes to
    part `gainer` (docs/design.md section 7, "Separating steps"; planned by core.realize.thin_steps).
    Every outward normal u of W has (t_loser - t_gainer).u >= 0, so each new contact separates or slides."""

    loser: int
    gainer: int
    normals: np.ndarray  # (m, 3) unit outward normals of W
    offsets: np.ndarray  # (m,) mm

    def __post_init__(self) -> None:
        self.normals = np.asarray(self.normals, dtype=float).reshape(-1, 3)
        self.offsets = np.asarray(self.offsets, dtype=float).reshape(-1)

    def to_dict(self) -> dict[str, Any]:
        return {
            "loser": self.loser,
            "gainer": self.gainer,
            "normals": self.normals.tolist(),
            "offsets": self.offsets.tolist(),
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "SeparatingStep":
        return SeparatingStep(d["loser"], d["gainer"], d["normals"], d["offsets"])


@dataclass
class InterfaceModel:
    """Directions, reference sphere and the interfaces of all neighbouring pairs; `steps`: separating
    steps against thin wedges (empty unless the cone faces alone make thin material)."""

    directions: np.ndarray
    sphere: ReferenceSphere
    pairs: list[PairInterface]
    steps: list[SeparatingStep] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.directions = np.asarray(self.directions, dtype=float).reshape(-1, 3)

    @property
    def n_parts(self) -> int:
        return len(self.directions)

    def to_dict(self) -> dict[str, Any]:
        return {
            "directions": self.directions.tolist(),
            "sphere": self.sphere.to_dict(),
            "pairs": [p.to_dict() for p in self.pairs],
            **({"steps": [s.to_dict() for s in self.steps]} if self.steps else {}),
        }

    @staticmethod
    def from_dict(d: dict[str, Any]) -> "InterfaceModel":
        return InterfaceModel(
            d["directions"],
            ReferenceSphere.from_dict(d["sphere"]),
            [PairInterface.from_dict(p) for p in d["pairs"]],
            [SeparatingStep.from_dict(s) for s in d.get("steps", [])],
        )
