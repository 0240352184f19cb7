"""What the realization's steps share: its options, the context they read and fill, tooth look-ups.

realize() (core/realize/realization.py) builds one RealizeContext and runs its steps over it in order
(docs/design.md section 4.4): teeth, thin pre-screen, split and dihedral repair, islands, tiling,
clearance, finite motion, rounds, self-intersection, thickness.  Lengths in mm, times in seconds.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field

import build123d as bd
import numpy as np

from core.geometry.tessellation import PartMesh
from core.model.cones import ConePartition
from core.model.interface import InterfaceModel, ReferenceSphere
from core.realize.fabrication import plane_key_faces
from core.side_process import SideTask


class RealizationError(RuntimeError):
    """The model cannot be realized as sound parts of this shape; the message says why."""


@dataclass(frozen=True)
class RealizeOptions:
    """realize()'s keyword options (mm, degrees, seconds); realize()'s docstring says what each does."""

    clearance: float = 0.0
    fillet: float = 0.0
    min_thickness: float | None = None
    min_dihedral_deg: float = 18.0
    motion_check: bool = True
    fillet_time_limit: float = 20.0
    fillet_budget: float = 40.0
    max_retries: int = 4
    max_repairs: int = 4
    allow_thin: bool = False
    thin_repairs: int = 2
    path_check: bool = False
    mill_radius: float = 0.0
    self_check: bool = False
    input_checked: bool = False
    tooth_corner: float = 0.0
    # predict the thin rule's clearance-driven repair before the first build (design.md 17.12);
    # off in a realization rebuilt by a thin repair, where the final rule decides as before
    predict_thin: bool = True
    # the caller's work on the nominal parts, run by the fillet stage once at most one of its children
    # computes (a core is idle there); design.md 17.19
    beside_rounds: Callable[[list[bd.Solid]], None] | None = None


@dataclass
class RealizeContext:
    """One realization in progress: the inputs, the model as repaired so far, and each stage's output.

    Stages fill the fields in order; a field is empty until the stage that makes it has run."""

    shape: bd.Solid  # the input solid (mm)
    opts: RealizeOptions
    model: InterfaceModel  # the teeth to build (every neighbouring pair present), changed by repairs
    part: ConePartition  # the cone partition of model's directions around its sphere centre
    lo: np.ndarray  # the shape's bounding box corners (mm)
    hi: np.ndarray
    diag: float  # its diagonal (mm)
    shape_vol: float  # its volume (mm^3)
    tau: float  # thinnest material the cut may make (mm)
    thin_repairs: int  # thickness repair rounds still allowed (the pre-screen may spend some)
    checks: dict = field(default_factory=dict)  # Realization.checks, filled stage by stage
    timings: dict[str, float] = field(default_factory=dict)  # seconds per stage
    flag_memo: dict[tuple[int, int], list[bool]] = field(default_factory=dict)  # cut_flags' cache
    # split: the nominal pieces (one Compound per part), the primitives' planes, exact facts per solid
    nominal: list[bd.Compound] = field(default_factory=list)
    nominal_planes: list = field(default_factory=list)
    measured: dict[int, dict] = field(default_factory=dict)  # hash(solid) -> {"valid", "volume"}
    # islands: the merges made (island and target solids kept for the clearance step), one solid per part
    merges: list[dict] = field(default_factory=list)
    nominal_parts: list[bd.Solid] = field(default_factory=list)
    nominal_meshes: list[PartMesh] = field(default_factory=list)
    # clearance and rounds: the final parts, the planes their cut faces lie on, their tessellations
    parts: list[bd.Solid] = field(default_factory=list)
    planes: list = field(default_factory=list)
    meshes: list[PartMesh] | None = None
    # the clearance parts' measured gaps, computing beside the later checks until record_gaps joins them
    gap_task: SideTask | None = None
    # rounds: the self-crossing screens made with the rounded parts' meshes (None: no meshes made there)
    round_screens: dict[int, dict] | None = None

    @property
    def tol(self) -> float:
        """Geometric tolerance of the checks (mm): 1e-6 of the diagonal."""
        return 1e-6 * self.diag

    @property
    def slab_margin(self) -> float:
        """How far inside its half-slab every tooth stays (mm): more than half the clearance, for the gaps."""
        return self.opts.clearance + 1e-4 * self.diag

    @property
    def pad(self) -> float:
        """How far the primitives reach beyond the bounding box (mm)."""
        return 0.1 * self.diag

    def cut_flags(self, s: bd.Shape, planes_now: list) -> list[bool]:
        """plane_key_faces, once per part and plane set (the dihedral check and the self-crossing
        screen ask for the same parts: 0.1 s per pass on a mesh-made part)."""
        key = (hash(s), id(planes_now))
        if key not in self.flag_memo:
            self.flag_memo[key] = plane_key_faces(s, planes_now, 10 * self.tol)
        return self.flag_memo[key]


def tooth_near(model: InterfaceModel, point: np.ndarray, reach: float) -> tuple[int, int] | None:
    """The tooth (pair index, tooth index) whose prism comes within reach of point (mm)."""
    from core.realize.tooth_distance import prism_distance

    best = None
    p = np.asarray(point, dtype=float)
    for pi, pair in enumerate(model.pairs):
        for ti, tooth in enumerate(pair.teeth):
            corners = pair.tooth_vertices(tooth)
            # the prism lies in the ball about its corners' mean through the farthest corner: a point
            # that ball's radius plus reach away cannot be within reach (skips most prisms' triangles)
            mid = corners.mean(axis=0)
            if np.linalg.norm(p - mid) - np.linalg.norm(corners - mid, axis=1).max() > reach * (1 + 1e-9) + 1e-9:
                continue
            d = prism_distance(corners, point)
            if d <= reach and (best is None or d < best[0]):
                best = (d, pi, ti)
    return None if best is None else (best[1], best[2])


def drop_tooth(model: InterfaceModel, pi: int, ti: int) -> InterfaceModel:
    """A copy of the model without tooth ti of pair pi."""
    m = copy.deepcopy(model)
    del m.pairs[pi].teeth[ti]
    return m


def translated(model: InterfaceModel, offset: np.ndarray) -> InterfaceModel:
    """The same design with centre and every tooth moved by `offset` (mm)."""
    m = copy.deepcopy(model)
    m.sphere = ReferenceSphere(m.sphere.center + offset, m.sphere.radius)
    for p in m.pairs:
        for t in p.teeth:
            t.center = t.center + offset
    return m
