"""The physical setting of a stability question: masses, supports and contacts between bodies.

Bodies are the free parts (renumbered 0..F-1, in part order) plus one support body, index F, that
never moves: the held parts merged into one, and/or the floor of `--ground`.  Contacts between two
held parts are internal to the support and dropped.  Gravity points along -up; masses are volume
times density, so forces are in weight units of (density x mm^3), i.e. "g" with density 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.errors import InputError
from core.kinematics.contact_set import PointContacts
from core.physics.geometry import PartGeometry

GROUND_REL_TOL = 3e-3  # points within this fraction of the bbox diagonal of the lowest one touch the floor
# (a scanned base is flat only to scan precision: the bunny's two base parts differ by 0.5 mm)
GROUND = -1  # "part index" of the floor in reports


@dataclass
class Setting:
    """Everything the solvers need, in one frame (mm).

    n_parts: K parts of the assembly; free: (F,) original indices of the free parts (body b is part free[b]);
    held: original indices merged into the support body F; ground: a floor under the lowest points.
    mass: (K,) volume x density; centroid: (K, 3) mm; up: unit vector (gravity is -up).
    contacts: point contacts between bodies 0..F (normal from body j into body i);
    gap: (m,) mm, the clearance of each contact point (its region's separation);
    part_i, part_j: (m,) original part indices (GROUND for the floor); length: bbox diagonal L (mm).
    """

    n_parts: int
    free: np.ndarray
    held: list[int]
    ground: bool
    mass: np.ndarray
    centroid: np.ndarray
    up: np.ndarray
    contacts: PointContacts
    gap: np.ndarray
    part_i: np.ndarray
    part_j: np.ndarray
    length: float

    @property
    def n_free(self) -> int:
        return len(self.free)

    @property
    def weight(self) -> float:
        """Total weight of the free parts (the unit the solvers scale forces by)."""
        return float(self.mass[self.free].sum())


def unit_up(up) -> np.ndarray:
    """`up` as a unit 3-vector; InputError when it is not one non-zero finite vector."""
    try:
        u = np.asarray(up, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"up must be a non-zero vector X,Y,Z (gravity points along -up), got {up!r}") from None
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
        raise InputError(f"up must be a non-zero vector X,Y,Z (gravity points along -up), got {[float(x) for x in u]}")
    return u / np.linalg.norm(u)


def held_parts(n_parts: int, directions: np.ndarray | None, held) -> list[int]:
    """Held parts: the ones named (0-based) plus those whose direction is zero."""
    out: set[int] = set()
    if held is not None:
        for h in held:
            if isinstance(h, bool) or int(h) != h or not 0 <= int(h) < n_parts:
                raise InputError(
                    f"held part index {h!r} (part {h + 1 if isinstance(h, int) else h} on the command "
                    f"line) is out of range: the assembly has {n_parts} parts, numbered 1..{n_parts} "
                    f"(0..{n_parts - 1} in Python)"
                )
            out.add(int(h))
    if directions is not None:
        out |= {k for k in range(n_parts) if np.linalg.norm(directions[k]) < 1e-12}
    return sorted(out)


def floor_contacts(geom: PartGeometry, up: np.ndarray) -> tuple[list[np.ndarray], list[int]]:
    """Per part touching the floor: the convex-hull vertices of its points within GROUND_REL_TOL * L of
    the lowest point of the assembly, projected onto the floor plane.  Tessellation nodes include every
    B-rep vertex, so polyhedral parts get their exact bottom polygons."""
    from scipy.spatial import ConvexHull, QhullError

    tol = GROUND_REL_TOL * geom.length
    clouds = geom.floor_clouds(up, tol)
    lowest = min(float((c @ up).min()) for c in clouds if len(c))
    u = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(up, u)
    hulls, parts = [], []
    for k, c in enumerate(clouds):
        low = c[(c @ up) <= lowest + tol]
        if not len(low):
            continue
        flat = low - np.outer(low @ up - lowest, up)  # onto the floor plane
        uv = np.column_stack([flat @ u, flat @ v])
        try:
            idx = ConvexHull(uv).vertices
        except (QhullError, ValueError):  # fewer than 3 points or collinear: an edge or a point on the floor
            idx = np.unique(
                [int(np.argmin(uv[:, 0])), int(np.argmax(uv[:, 0])), int(np.argmin(uv[:, 1])), int(np.argmax(uv[:, 1]))]
            )
        hulls.append(flat[idx])
        parts.append(k)
    return hulls, parts


def build_setting(
    geom: PartGeometry,
    contacts: PointContacts,
    region_gap: np.ndarray,
    *,
    directions,
    held,
    ground: bool,
    up,
    density: float,
) -> Setting:
    """Merge held parts into the support body, add the floor contacts, compute masses."""
    k = len(geom.solids)
    up = unit_up(up)
    if not np.isfinite(density) or density <= 0:
        raise InputError(f"density must be a positive number (mass per mm^3), got {density}")
    hold = held_parts(k, directions, held)
    if ground and hold:
        raise InputError("give either held parts (--held, or zero directions) or --ground, not both")
    if not ground and not hold:
        raise InputError(
            "nothing supports the assembly: hold parts (--held I,J or a zero direction) or rest "
            "it on the floor (--ground)"
        )
    if len(hold) == k:
        raise InputError("every part is held; leave at least one part free")
    free = np.array([p for p in range(k) if p not in hold], dtype=int)
    body = np.full(k, len(free), dtype=int)
    body[free] = np.arange(len(free))
    mass = density * geom.volumes
    centroid = geom.centroids.copy()
    length = geom.length

    bi, bj = body[contacts.part_i], body[contacts.part_j]
    keep = bi != bj  # both held: internal to the support
    pos, nrm = [contacts.positions[keep]], [contacts.normals[keep]]
    b_i, b_j = [bi[keep]], [bj[keep]]
    p_i, p_j = [contacts.part_i[keep]], [contacts.part_j[keep]]
    gap = [np.asarray(region_gap, dtype=float)[contacts.region[keep]]]
    region = [contacts.region[keep]]
    if ground:
        next_region = int(contacts.region.max()) + 1 if len(contacts) else 0
        for hull, part in zip(*floor_contacts(geom, up)):
            pos.append(hull)
            nrm.append(np.tile(up, (len(hull), 1)))  # the floor pushes along +up: from the floor into the part
            b_i.append(np.full(len(hull), body[part]))
            b_j.append(np.full(len(hull), len(free)))
            p_i.append(np.full(len(hull), part))
            p_j.append(np.full(len(hull), GROUND))
            gap.append(np.zeros(len(hull)))
            region.append(np.full(len(hull), next_region))
            next_region += 1
    pc = PointContacts(np.vstack(pos), np.vstack(nrm), np.concatenate(b_i), np.concatenate(b_j), np.concatenate(region))
    return Setting(
        k,
        free,
        hold,
        bool(ground),
        mass,
        centroid,
        up,
        pc,
        np.concatenate(gap),
        np.concatenate(p_i),
        np.concatenate(p_j),
        length,
    )
