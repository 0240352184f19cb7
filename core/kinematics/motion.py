"""Algorithm 1: does an assembly come apart by exactly one motion, and is that motion coordinate?

Steps, on the contact matrix B with the last part fixed (paper Section 3):

1. Eq. 4 (`max_opening`) finds a motion Y* in the relative interior of the motion cone
   W = {Y : B.Y >= 0}: it opens every row that any motion can open.
2. No row opens: if B has full column rank the assembly is in deadlock (and a Gordan
   certificate proves it independently of the LP); otherwise its motions only slide (a drawer,
   a peg turning in a round hole): there is no separating contact.
3. Rows are classified under Y* (Def. 3.2): sliding |b.Y*| <= eps |Y*|, separating, blocking.
4. Prop. 3.3: the sliding rows projected onto Y*-perp (B~ = B_s E) must be in deadlock: full
   column rank and lambda > 0 with B_s^T lambda = 0 (a Gordan certificate); without a certificate
   an LP looks for a deviation that opens a sliding row.  Otherwise the escaping deviation motion
   is reported.
5. Def. 3.1: the motion is coordinate when no two parts, the fixed one included, have the same twist.
6. With requested directions, the motion must be the requested one (each part translating along
   its direction, relative to the fixed part), and the requested motion is classified too.

The disassembly DOF is dim span W = ncols - rank(B restricted to the rows Y* cannot open).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Callable

import numpy as np

from core.kinematics.contact_set import PointContacts
from core.kinematics.lp import (
    gordan_certificate,
    max_opening,
    null_space,
    numerical_rank,
    orthogonal_complement,
    singular_values,
)
from core.kinematics.matrix import ContactMatrix, contact_matrix

CLASS_TOL = 1e-6  # |b.Y| <= CLASS_TOL |Y| counts as sliding (rows are unit)
SAME_TWIST_TOL = 1e-6  # twists closer than this (relative to the largest) are "the same motion"
MATCH_TOL = 1e-5  # 1 - cos(angle) between found and requested motion


class ContactClass(StrEnum):
    """A contact point's class under a motion (section 3; the paper's Fig. 4): its normal speed is zero
    (sliding), opening (separating) or closing (blocking)."""

    SLIDING = "sliding"
    SEPARATING = "separating"
    BLOCKING = "blocking"


CONTACT_CLASSES = tuple(c.value for c in ContactClass)  # in report order


def worst_class(labels) -> str:
    """The class of a region from its points' classes: blocking beats separating beats sliding."""
    for c in (ContactClass.BLOCKING, ContactClass.SEPARATING):
        if c in labels:
            return c.value
    return ContactClass.SLIDING.value


@dataclass
class Classification:
    """Contacts classified under one motion."""

    labels: np.ndarray  # per contact: a ContactClass value (numpy strings)
    under: str  # "found" or "requested"

    def counts(self) -> dict[str, int]:
        return {c: int(np.sum(self.labels == c)) for c in CONTACT_CLASSES}


def classify(rows: np.ndarray, y: np.ndarray, under: str) -> Classification:
    s = rows @ (y / np.linalg.norm(y))
    sliding, separating, blocking = CONTACT_CLASSES
    labels = np.where(s > CLASS_TOL, separating, np.where(s < -CLASS_TOL, blocking, sliding))
    return Classification(labels, under)


@dataclass
class MotionReport:
    """The verdict of Algorithm 1 with everything needed to explain it."""

    n_parts: int
    unique_coordinate_motion: bool
    deadlock: bool
    coordinate: bool
    unique: bool
    dof: int
    reason: str
    motion: np.ndarray | None  # (K, 6) world twists [t, w], fixed part zero
    escaping_motion: np.ndarray | None  # (K, 6) a second motion when not unique
    matches_directions: bool | None
    classification: Classification | None
    requested_classification: Classification | None
    part_i: np.ndarray
    part_j: np.ndarray
    n_contacts: int
    certificate: dict[str, Any] = field(default_factory=dict)
    sigma_ratio: float = 0.0  # sigma_min / sigma_max of the projected sliding rows
    extra: dict[str, Any] = field(default_factory=dict)
    # set by core.verify (None where no contact detection ran): were touching curved faces searched for,
    # and the verdict on the planar contacts alone when curved ones withheld a "yes"
    curved_analysed: bool | None = None
    planar_unique_coordinate_motion: bool | None = None
    # core.verify's ContactDetection (polygons and point contacts), for callers that reuse it; not in to_dict
    detection: Any = field(default=None, repr=False, compare=False)

    def __bool__(self) -> bool:
        return self.unique_coordinate_motion

    def __repr__(self) -> str:  # the arrays make the dataclass repr unreadable
        return (
            f"MotionReport(unique_coordinate_motion={self.unique_coordinate_motion}, dof={self.dof}, "
            f"n_parts={self.n_parts}, n_contacts={self.n_contacts}, reason={self.reason!r})"
        )

    def contact_counts(self) -> dict[str, Any]:
        cls = self.classification or self.requested_classification
        out: dict[str, Any] = {"classified_under": cls.under if cls else None, "total": self.n_contacts}
        if cls is None:
            out.update({**dict.fromkeys(CONTACT_CLASSES, 0), "by_pair": {}})
            return out
        out.update(cls.counts())
        by_pair: dict[str, dict[str, int]] = {}
        for a, b, lab in zip(self.part_i, self.part_j, cls.labels):
            lo, hi = sorted((int(a), int(b)))
            key = f"{lo + 1}-{hi + 1}"
            entry = by_pair.setdefault(key, dict.fromkeys(CONTACT_CLASSES, 0))
            entry[str(lab)] += 1
        out["by_pair"] = dict(sorted(by_pair.items()))
        if self.requested_classification is not None and cls is not self.requested_classification:
            out["requested"] = self.requested_classification.counts()
        return out

    def to_dict(self) -> dict[str, Any]:
        def twists(m):
            return None if m is None else [[float(v) for v in row] for row in m]

        d = {
            "unique_coordinate_motion": bool(self.unique_coordinate_motion),
            "deadlock": bool(self.deadlock),
            "coordinate": bool(self.coordinate),
            "unique": bool(self.unique),
            "dof": int(self.dof),
            "reason": self.reason,
            "n_parts": self.n_parts,
            "motion": twists(self.motion),
            "escaping_motion": twists(self.escaping_motion),
            "matches_directions": self.matches_directions,
            "contacts": self.contact_counts(),
            "certificate": self.certificate,
            "sigma_ratio": float(self.sigma_ratio),
        }
        d.update(self.extra)
        if self.curved_analysed is not None:
            d["curved_contacts"] = "analysed" if self.curved_analysed else "not analysed"
        if self.planar_unique_coordinate_motion is not None:
            d["planar_unique_coordinate_motion"] = self.planar_unique_coordinate_motion
        return d


def _scaled_world(cm: ContactMatrix, y: np.ndarray) -> np.ndarray:
    """World twists of y, scaled so the fastest part's reference-point speed is 1."""
    cond = cm.twists(y)
    speed = np.linalg.norm(cond, axis=1).max()
    world = cm.world_twists(y / speed)
    # round-off below 1e-9 of the motion is noise: print it as zero
    world[np.abs(world) < 1e-9 * np.abs(world).max()] = 0.0
    return world


def _part_list(parts) -> str:
    return ", ".join(str(p + 1) for p in parts)


def _same_twist_groups(cm: ContactMatrix, y: np.ndarray) -> list[list[int]]:
    """Groups of parts (>= 2) that move identically under y (conditioned frame, fixed part zero)."""
    tw = cm.twists(y / np.linalg.norm(y))
    scale = np.linalg.norm(tw, axis=1).max()
    groups, seen = [], set()
    for a in range(cm.n_parts):
        if a in seen:
            continue
        same = [b for b in range(cm.n_parts) if np.linalg.norm(tw[a] - tw[b]) <= SAME_TWIST_TOL * scale]
        seen.update(same)
        if len(same) > 1:
            groups.append(same)
    return groups


def requested_vector(cm: ContactMatrix, directions) -> np.ndarray:
    d = np.asarray(directions, dtype=float).reshape(-1, 3)
    if len(d) != cm.n_parts:
        raise ValueError(f"{len(d)} directions for {cm.n_parts} parts")
    return cm.conditioned_from_translations(d)


def analyze(
    contacts: PointContacts, n_parts: int, directions=None, reference=None, length: float | None = None
) -> MotionReport:
    """Run Algorithm 1 on point contacts between n_parts parts (the last one is held fixed)."""
    cm = contact_matrix(contacts, n_parts, reference=reference, length=length)
    rows, n = cm.rows, cm.n_columns
    y_req = None if directions is None else requested_vector(cm, directions)
    req_cls = None
    if y_req is not None and np.linalg.norm(y_req) > 0 and len(rows):
        req_cls = classify(rows, y_req, "requested")
    report = functools.partial(_report, cm, n_parts, y_req, req_cls)
    if len(rows) == 0:
        return report(
            dof=n,
            reason="no contacts: the parts do not touch, so every part moves freely",
            escaping_motion=_scaled_world(cm, np.eye(n)[0]),
        )

    opening = max_opening(rows)
    sliding = ~opening.opened
    # Rows that never open but already have full column rank admit no motion at all: what the
    # LP "opened" then came from its round-off slack on an ill-conditioned system.
    if not opening.opened.any() or numerical_rank(rows[sliding]) == n:
        rank = numerical_rank(rows)
        if rank == n:
            cert = gordan_certificate(rows)
            return report(
                deadlock=True,
                dof=0,
                certificate=_certificate_record("gordan", cert),
                reason="deadlock: no motion opens any contact; the assembly cannot come apart" + _blocked_note(req_cls),
            )
        free = null_space(rows, n)
        return report(
            dof=n - rank,
            escaping_motion=_scaled_world(cm, free[:, 0]),
            reason=f"no separating contact: the only motions ({n - rank} DOF) slide along every "
            "contact without opening any (e.g. a drawer in a closed slot or a peg turning "
            "in a round hole)",
        )

    y_star = _polish(opening.y, rows[sliding], rows[opening.opened])
    cls = classify(rows, y_star, "found")
    dof = n - numerical_rank(rows[sliding])
    common = dict(motion=_scaled_world(cm, y_star), classification=cls, dof=dof)
    n_block = int(np.sum(cls.labels == ContactClass.BLOCKING))
    if n_block:  # Eq. 4 cannot return this beyond its slack; guard against solver trouble
        return report(**common, reason=f"the motion found penetrates {n_block} contact(s): solver inconsistency")
    return _judge_motion(report, cm, rows[sliding], y_star, y_req, req_cls, common)


def _report(cm: ContactMatrix, n_parts: int, y_req, req_cls, **kw) -> MotionReport:
    """A MotionReport with Algorithm 1's defaults (no motion, nothing unique) overridden by kw; with
    requested directions, matches_directions is False unless kw says otherwise."""
    base: dict[str, Any] = dict(
        n_parts=n_parts,
        unique_coordinate_motion=False,
        deadlock=False,
        coordinate=False,
        unique=False,
        motion=None,
        escaping_motion=None,
        matches_directions=None,
        classification=None,
        requested_classification=req_cls,
        part_i=cm.part_i,
        part_j=cm.part_j,
        n_contacts=len(cm.rows),
    )
    base.update(kw)
    if y_req is not None and base["matches_directions"] is None:
        base["matches_directions"] = False
    return MotionReport(**base)


def _judge_motion(
    report: Callable[..., MotionReport],
    cm: ContactMatrix,
    sliding_rows: np.ndarray,
    y_star: np.ndarray,
    y_req: np.ndarray | None,
    req_cls,
    common: dict[str, Any],
) -> MotionReport:
    """Algorithm 1 after the opening motion y_star was found: is it unique (Prop. 3.3 on the sliding
    rows projected onto Y*-perp, with a Gordan certificate or the LP), coordinate (no parts moving as
    one), and along the requested motion y_req (req_cls: the contacts classified under it)?  common: the
    report fields already known."""
    n, n_parts = cm.n_columns, cm.n_parts
    e = orthogonal_complement(y_star)
    projected = sliding_rows @ e
    sv = singular_values(projected)
    sigma_ratio = float(sv[n - 2] / sv[0]) if len(sv) >= n - 1 and sv[0] > 0 else 0.0
    deviations = null_space(projected, n - 1) if len(projected) else np.eye(n - 1)
    if deviations.shape[1] > 0:
        escape = e @ deviations[:, 0]
        return report(
            **common,
            sigma_ratio=sigma_ratio,
            escaping_motion=_scaled_world(cm, escape),
            reason=f"not unique: the sliding contacts leave {deviations.shape[1]} deviation(s) from the "
            f"motion free (disassembly DOF {common['dof']})",
        )
    # Full rank and lambda > 0 with B_s^T lambda = 0 prove B~ in deadlock (Gordan); only without such a
    # certificate is the LP asked for a deviation that opens a sliding row
    cert = gordan_certificate(sliding_rows)
    if not cert.found:
        dev_open = max_opening(projected)
        if dev_open.opened.any():
            escape = e @ dev_open.y
            return report(
                **common,
                sigma_ratio=sigma_ratio,
                escaping_motion=_scaled_world(cm, escape),
                reason="not unique: the sliding condition fails, a deviation from the motion opens "
                f"{int(dev_open.opened.sum())} sliding contact(s)",
            )
    certificate = _certificate_record("gordan-projected", cert)

    groups = _same_twist_groups(cm, y_star)
    matches = None
    if y_req is not None:
        cos = float(y_star @ y_req / np.linalg.norm(y_req)) if np.linalg.norm(y_req) > 0 else -1.0
        matches = 1.0 - cos <= MATCH_TOL
    if groups:
        speeds = np.linalg.norm(cm.twists(y_star), axis=1)
        moving = [k for k in range(n_parts) if speeds[k] > SAME_TWIST_TOL * speeds.max()]
        detail = "; ".join(f"parts {_part_list(g)} move as one" for g in groups)
        if len(moving) == 1:
            detail = f"only part {moving[0] + 1} moves, the others stay together"
        return report(
            **common,
            unique=True,
            matches_directions=matches,
            certificate=certificate,
            sigma_ratio=sigma_ratio,
            reason=f"unique but not coordinate: {detail} (a sequential step, not a coordinate motion)",
        )
    if matches is False:
        return report(
            **common,
            unique=True,
            coordinate=True,
            matches_directions=False,
            certificate=certificate,
            sigma_ratio=sigma_ratio,
            reason="the unique coordinate motion does not match the requested directions" + _blocked_note(req_cls),
        )
    return report(
        **common,
        unique=True,
        coordinate=True,
        matches_directions=matches,
        certificate=certificate,
        sigma_ratio=sigma_ratio,
        unique_coordinate_motion=True,
        reason="unique coordinate motion" + (" along the requested directions" if matches else ""),
    )


def _certificate_record(kind: str, cert) -> dict[str, Any]:
    """JSON form of a Gordan certificate: lambda >= 1 with B^T lambda ~ 0 (on the named rows)."""
    if not cert.found:
        return {"kind": kind, "found": False}
    return {
        "kind": kind,
        "found": True,
        "relative_residual": cert.residual,
        "lambda_sum": cert.opening_bound,
        "lambda_max": float(cert.weights.max()),
    }


def _polish(y: np.ndarray, sliding_rows: np.ndarray, opened_rows: np.ndarray) -> np.ndarray:
    """Project the LP motion onto the null space of the sliding rows.

    The LP may use its round-off slack to add a ~1e-7 twist; the exact motion keeps every
    sliding row at exactly zero.  Keep the projection only if it still opens the opened rows.
    """
    y = y / np.linalg.norm(y)
    if len(sliding_rows) == 0:
        return y
    basis = null_space(sliding_rows, len(y))
    if basis.shape[1] == 0:
        return y
    p = basis @ (basis.T @ y)
    if np.linalg.norm(p) < 0.5 or np.any(opened_rows @ p <= 0):
        return y
    return p / np.linalg.norm(p)


def _blocked_note(req_cls: Classification | None) -> str:
    if req_cls is None:
        return ""
    n_block = req_cls.counts()[ContactClass.BLOCKING]
    return f"; the requested motion is blocked by {n_block} contact(s)" if n_block else ""
