"""`core.verify`: Algorithm 1 on real B-rep parts (files or build123d / CadQuery / OCP shapes).

Contacts are found on the geometry (coplanar opposite planar faces, optionally `gap` apart),
then `core.kinematics.motion.analyze` decides.  Touching curved faces cannot be turned into
planar contacts: they are listed, and a "yes" is withheld while any exist.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np

from core import api_args
from core.errors import InputError
from core.kinematics.motion import MotionReport, analyze, worst_class
from core.model.cones import check_directions

OVERLAP_REL_TOL = 1e-6  # common volume above this fraction of the smaller part means overlap


def _as_inputs(parts) -> list:
    if isinstance(parts, (str, bytes)) or not isinstance(parts, Sequence):
        return [parts]
    return list(parts)


def verify(parts, directions=None, gap: float = 0.0, reference=None, curved: bool = True) -> MotionReport:
    """Does the assembly come apart by a unique coordinate motion?

    parts:      file paths (STEP with K solids, BREP, several files) and/or shapes, in part order.
    directions: optional (K, 3) requested directions, one per part; the found motion must match.
    gap:        mm; faces up to this far apart still count as in contact (clearance).
    curved:     look for touching curved faces (a "yes" is withheld while any exist).  False skips that
                search, for callers that know their curved faces are rounds offset within the gap whose
                normals lie across the motion (they can only remove motions); the report then says
                curved_analysed False.
    """
    from threadpoolctl import threadpool_limits

    # the matrices are small (<= 10^4 x 84): threaded BLAS only spins, 1.8 s instead of 3 ms per SVD on 2 busy cores
    with threadpool_limits(limits=1):
        return _verify(parts, directions, gap, reference, curved)


def _verify(parts, directions, gap: float, reference, curved: bool = True) -> MotionReport:
    from core.contacts.overlap import overlap_volumes
    from core.contacts.planar import detect_contacts
    from core.io.parts import load_parts

    t0 = time.perf_counter()
    gap = api_args.number("gap", gap)
    loaded = load_parts(_as_inputs(parts))
    if len(loaded) < 2:
        raise InputError(
            f"found {len(loaded)} solid; an assembly needs at least 2 parts "
            "(give a STEP file with several solids, or several files)"
        )
    solids = [p.solid for p in loaded]
    if directions is not None:
        d = api_args.directions(directions)
        if len(d) != len(solids):
            raise InputError(
                f"{len(d)} directions given for {len(solids)} parts; give one direction per part, in part order"
            )
        d = check_directions(d)
    else:
        d = None
    if gap < 0 or not np.isfinite(gap):
        raise InputError(f"--gap must be a non-negative number of millimetres, got {gap}")
    t_load = time.perf_counter()
    overlaps = overlap_volumes(solids, OVERLAP_REL_TOL, gap=gap)
    if overlaps:
        i, j, vol = overlaps[0]
        raise InputError(
            f"parts {i + 1} ({loaded[i].label}) and {j + 1} ({loaded[j].label}) overlap by "
            f"{vol:.6g} mm^3; parts of an assembly must only touch"
        )
    detection = detect_contacts(solids, gap=gap, curved=curved)
    t_contacts = time.perf_counter()
    report = analyze(detection.contacts, len(solids), directions=d, reference=reference)
    t_lp = time.perf_counter()
    _withhold_for_unsupported(report, detection.unsupported)
    report.detection = detection
    report.curved_analysed = bool(curved)
    report.extra.update(
        {
            "labels": [p.label for p in loaded],
            "unsupported_contacts": detection.unsupported,
            "regions": _classified_regions(report, detection),
            "gap": gap,
            "timings": {
                "load": t_load - t0,
                "contacts": t_contacts - t_load,
                "kinematics": t_lp - t_contacts,
                "total": t_lp - t0,
            },
        }
    )
    return report


def _withhold_for_unsupported(report: MotionReport, unsupported: list[dict[str, Any]]) -> None:
    if not unsupported:
        return
    note = (
        f"{len(unsupported)} touching curved face pair(s) could not be analysed (only planar contacts are "
        "supported); the verdict covers the planar contacts only"
    )
    # the verdict on the planar contacts alone, for callers that know where the curved faces come from
    report.planar_unique_coordinate_motion = bool(report.unique_coordinate_motion)
    if report.unique_coordinate_motion:
        report.unique_coordinate_motion = False
        report.reason = f"not proven: {note}"
    else:
        report.reason = f"{report.reason}; {note}"


def _classified_regions(report: MotionReport, detection) -> list[dict[str, Any]]:
    """One entry per planar contact region, with the class of its worst point."""
    cls = report.classification or report.requested_classification
    regions = []
    for idx, region in enumerate(detection.regions):
        entry = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in region.items()}
        if cls is not None:
            labels = set(cls.labels[detection.contacts.region == idx])
            entry["class"] = worst_class(labels)
        regions.append(entry)
    return regions
