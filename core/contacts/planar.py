"""Point contacts from B-rep solids: coplanar opposite planar faces of different parts.

Two planar faces of different parts are in contact when their planes coincide with opposite
outward normals (within a tolerance relative to the model size; with `gap` > 0, faces up to
`gap` mm apart still count).  Their overlap (faces with holes and non-convex faces included)
is computed in plane coordinates with shapely; every connected overlap region contributes the
vertices of its convex hull as point contacts.  The contact condition
n.[(t_i - t_j) + (w_i - w_j) x r] >= 0 is affine in r, so the hull vertices are exactly
equivalent to the whole region.

Faces are matched by plane clusters and bounding boxes (core.contacts.matching), so the cost
grows about linearly with the face count.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from core.contacts.curved import touching_curved_faces
from core.contacts.faces import FaceTable, face_table
from core.contacts.matching import candidate_face_pairs
from core.contacts.regions import overlap_regions, pair_frames
from core.errors import InputError
from core.kinematics.contact_set import PointContacts


@dataclass
class ContactTolerances:
    """Tolerances used, all derived from the model length (bbox diagonal, mm)."""

    length: float  # bbox diagonal of all parts (mm)
    distance: float  # planes this close (mm) count as coincident
    angle: float  # normals this close to opposite (rad) count as opposite
    gap: float  # user clearance (mm): faces up to this far apart count
    sliver: float  # overlap regions thinner than this (mm) are round-off, not contact

    def to_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


@dataclass
class ContactDetection:
    """Result of contact detection.

    contacts:    PointContacts; normal points FROM part_j INTO part_i (part j's outward face
                 normal), part_i < part_j; region = index into `regions`.
    regions:     one dict per planar overlap region: part_i, part_j, normal [3], area (mm^2),
                 points [[x, y, z], ...] (hull vertices), separation (mm, 0 when touching),
                 faces [index of the face in part i's build123d Solid.faces(), same in part j].
    unsupported: one dict per pair of touching faces of different parts where at least one is
                 curved: part_i, part_j, surface_i, surface_j (type names), location [3], distance.
    tolerances:  the tolerances used.
    n_faces:     face count; timings: seconds per stage.
    """

    contacts: PointContacts
    regions: list[dict[str, Any]]
    unsupported: list[dict[str, Any]]
    tolerances: ContactTolerances
    n_faces: int = 0
    timings: dict[str, float] = field(default_factory=dict)

    def pair_counts(self) -> dict[tuple[int, int], int]:
        """Number of point contacts per part pair (i, j), i < j."""
        out: dict[tuple[int, int], int] = {}
        for a, b in zip(self.contacts.part_i.tolist(), self.contacts.part_j.tolist()):
            out[(a, b)] = out.get((a, b), 0) + 1
        return out


def _to_topods(solids) -> list:
    out = []
    for k, s in enumerate(solids):
        topo = getattr(s, "wrapped", s)
        if topo is None or topo.IsNull():
            raise InputError(f"part {k + 1} is an empty shape; give every part as a solid")
        out.append(topo)
    return out


def _face_index_in_part(table: FaceTable) -> np.ndarray:
    """Index of each face inside its own part."""
    idx = np.zeros(len(table.part), dtype=int)
    counts: dict[int, int] = {}
    for k, p in enumerate(table.part.tolist()):
        idx[k] = counts.get(p, 0)
        counts[p] = idx[k] + 1
    return idx


def _region_records(table: FaceTable, fr, reg) -> tuple[list[dict[str, Any]], PointContacts]:
    local = _face_index_in_part(table)
    records: list[dict[str, Any]] = []
    for r, (p, area, pts) in enumerate(zip(reg.pair.tolist(), reg.area.tolist(), reg.points)):
        f, g = int(fr.f[p]), int(fr.g[p])
        records.append(
            {
                "part_i": int(table.part[f]),
                "part_j": int(table.part[g]),
                "normal": fr.n_j[p].tolist(),
                "area": float(area),
                "points": pts.tolist(),
                "separation": float(fr.sep[p]),
                "faces": [int(local[f]), int(local[g])],
            }
        )
    if not reg.points:
        return records, PointContacts(np.zeros((0, 3)), np.zeros((0, 3)), [], [], [])
    counts = np.array([len(x) for x in reg.points])
    p = np.repeat(reg.pair, counts)
    contacts = PointContacts(
        np.vstack(reg.points),
        fr.n_j[p],
        table.part[fr.f[p]],
        table.part[fr.g[p]],
        np.repeat(np.arange(len(reg.points)), counts),
    )
    return records, contacts


def detect_contacts(
    solids,
    gap: float = 0.0,
    *,
    distance_rel: float = 1e-7,
    angle: float = 1e-7,
    sliver_rel: float = 1e-6,
    curved: bool = True,
) -> ContactDetection:
    """Planar point contacts between parts, and touching curved faces (reported, not used).

    solids: one solid per part (build123d Solid or OCP TopoDS_Shape), part index = list index.
    gap: clearance (mm >= 0): parallel opposite faces up to `gap` apart still count as contacts.
    distance_rel: coincidence tolerance as a fraction of the bbox diagonal; angle (rad) for normals.
    sliver_rel: overlap regions thinner than this fraction of the diagonal are ignored (round-off).
    """
    if not np.isfinite(gap) or gap < 0:
        raise InputError(f"gap must be a finite number >= 0 (mm), got {gap}")
    if len(solids) == 0:
        raise InputError("no parts given to contact detection")
    t0 = time.perf_counter()
    table = face_table(_to_topods(solids))
    if len(table.faces) == 0:
        raise InputError("the parts have no faces; give closed solids")
    t1 = time.perf_counter()
    length = table.length
    if not np.isfinite(length) or length <= 0:
        raise InputError("the parts have no extent (empty or degenerate shapes)")
    # coordinates far from the origin carry absolute round-off: add it to the distance tolerance
    far = float(np.nanmax(np.abs(table.bbox))) if len(table.bbox) else 0.0
    dist = distance_rel * length + 1e-14 * far
    tol = ContactTolerances(length, dist, float(angle), float(gap), max(sliver_rel * length, 4 * dist))
    pairs = candidate_face_pairs(table, tol.angle, tol.distance, tol.gap, tol.sliver)
    t2 = time.perf_counter()
    frames = pair_frames(table, pairs)
    regions, contacts = _region_records(table, frames, overlap_regions(table, frames, tol.sliver))
    t3 = time.perf_counter()
    unsupported = touching_curved_faces(table, tol.distance + tol.gap) if curved else []
    t4 = time.perf_counter()
    return ContactDetection(
        contacts,
        regions,
        unsupported,
        tol,
        len(table.faces),
        {"faces": t1 - t0, "match": t2 - t1, "overlap": t3 - t2, "curved": t4 - t3, "total": t4 - t0},
    )
