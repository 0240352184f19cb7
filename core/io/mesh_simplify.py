"""Simplify a closed mesh for the B-rep path, with fallbacks: never a decimation that breaks the surface.

The B-rep booleans of the realization need a few thousand faces (docs/design.md section 8), so a mesh input is
decimated; the mesh outputs are cut from the full mesh (core.io.mesh_parts), the STEP comes from this
simplified copy.  A candidate is accepted only when it is

* a closed 2-manifold (every edge shared by exactly two triangles) with no sliver triangles once
  core.io.mesh_clean has collapsed or flipped them away (OCCT's mesh-to-B-rep conversion drops slivers),
* free of crossing triangles (when the caller checks self-intersection),
* within DEVIATION_LIMIT of the full surface (two-sided sampled Hausdorff, core.io.mesh_deviation).

The face count comes from that deviation budget (docs/design.md section 20): the first count is the
caller's target; a closed candidate that deviates too much sets the next count from its deviation
(next_target), a broken one a slightly larger count; up to `max_target` faces.  At each count, quadric edge
collapse (fast-simplification), then fast quadric mesh reduction (pyfqmr).  Both run on the mesh scaled to a
NORMAL_DIAGONAL bounding-box diagonal (their collapse thresholds are absolute), then scaled back.  When no
closed candidate up to the cap is within the budget, the closest closed one is used and its deviation
reported; the full mesh when none was closed.  Lengths in mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from core.io.mesh_clean import clean_for_brep, height_tolerance, sliver_mask
from core.io.mesh_deviation import DEVIATION_LIMIT, Deviation, hausdorff

Mesh = tuple[np.ndarray, np.ndarray]


def fast_simplification_decimate(vertices: np.ndarray, faces: np.ndarray, target: int) -> Mesh:
    """Quadric decimation to about `target` triangles (fast-simplification)."""
    import fast_simplification

    v, f = fast_simplification.simplify(
        np.ascontiguousarray(vertices, dtype=float),
        np.ascontiguousarray(faces, dtype=np.int64),
        target_count=int(target),
    )
    return np.asarray(v, dtype=float), np.asarray(f, dtype=np.int64)


def pyfqmr_decimate(vertices: np.ndarray, faces: np.ndarray, target: int) -> Mesh:
    """Fast quadric mesh reduction to about `target` triangles (pyfqmr), borders kept."""
    import pyfqmr

    s = pyfqmr.Simplify()
    s.setMesh(np.ascontiguousarray(vertices, dtype=float), np.ascontiguousarray(faces, dtype=np.int32))
    s.simplify_mesh(target_count=int(target), aggressiveness=7, preserve_border=True, verbose=False)
    v, f, _ = s.getMesh()
    return np.asarray(v, dtype=float), np.asarray(f, dtype=np.int64)


# Both simplifiers (sp4cerat's algorithm) collapse every edge whose quadric error (mm^2) is below
# 1e-9 * (iteration + 3)^aggressiveness, an absolute threshold: on the Stanford bunny's 0.25 mm diagonal
# every edge passes at once and they collapse in index order (0.77 % deviation at 5,000 faces, 0.23 % at
# this size; docs/design.md section 20).  So they run on the mesh scaled to this diagonal.
NORMAL_DIAGONAL = 1000.0

SIMPLIFIERS: list[tuple[str, Callable[[np.ndarray, np.ndarray, int], Mesh]]] = [
    ("fast-simplification", fast_simplification_decimate),
    ("pyfqmr", pyfqmr_decimate),
]


@dataclass
class Simplified:
    """The accepted surface, which simplifier made it, and every attempt with why it was refused."""

    vertices: np.ndarray
    faces: np.ndarray
    method: str  # a simplifier's name, or "full mesh"
    target: int  # face count asked of that simplifier (full mesh: its own count)
    deviation: Deviation | None  # None for the full mesh (no deviation)
    reason: str  # why this face count: the budget met, the cap reached, or no closed candidate
    attempts: list[dict[str, Any]] = field(default_factory=list)


def closed_manifold_defect(faces: np.ndarray) -> str | None:
    """None for a closed 2-manifold triangle set, else what is wrong with it."""
    from core.io.mesh import edge_counts

    if len(faces) < 4:
        return f"only {len(faces)} triangles"
    _, _, counts = edge_counts(faces)
    if np.any(counts == 1):
        return f"open boundary of {int(np.sum(counts == 1))} edges"
    if np.any(counts > 2):
        return f"{int(np.sum(counts > 2))} non-manifold edges"
    return None


def _merged(v: np.ndarray, f: np.ndarray) -> Mesh:
    """The simplifier's output with coincident vertices merged (1e-9 of the size; quadric collapse leaves
    some unmerged) and the triangles that then repeat a vertex dropped, as repair_mesh does."""
    from core.io.mesh import _drop_unreferenced, _merge_vertices

    v, f, _ = _merge_vertices(v, f, 1e-9 * float(np.linalg.norm(np.ptp(v[np.unique(f)], axis=0))))
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])]
    v, f, _ = _drop_unreferenced(v, f)
    return v, f


def _defect(v: np.ndarray, f: np.ndarray, check_self_intersection: bool) -> str | None:
    from core.geometry.self_intersection import count_self_intersections

    bad = closed_manifold_defect(f)
    if bad is None:
        n = int(np.sum(sliver_mask(v, f, height_tolerance(v, f))))
        bad = f"{n} sliver triangles left after cleaning (the B-rep would drop them)" if n else None
    if bad is None and check_self_intersection:
        n, _ = count_self_intersections(v, f)
        if n:
            bad = f"{n} crossing triangle pairs"
    return bad


def decimate_normalized(
    run: Callable[[np.ndarray, np.ndarray, int], Mesh], vertices: np.ndarray, faces: np.ndarray, target: int
) -> Mesh:
    """`run` on the mesh centred and scaled to a NORMAL_DIAGONAL diagonal, its output scaled back (mm)."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre, scale = 0.5 * (lo + hi), NORMAL_DIAGONAL / float(np.linalg.norm(hi - lo))
    v, f = run((vertices - centre) * scale, faces, target)
    return v / scale + centre, f


def next_target(target: int, share: float, limit: float, cap: int) -> int:
    """The face count to try after a closed candidate of `target` faces deviated `share` > `limit`.

    A quadric decimation's deviation falls about as 1/faces on a smooth surface (it grows with the
    squared edge length, and edge^2 ~ area / faces): aim 15 % under the limit, growing 1.25x to 4x."""
    grow = min(max(share / (0.85 * limit), 1.25), 4.0)
    return min(math.ceil(target * grow), cap)


def _candidate(
    run: Callable[[np.ndarray, np.ndarray, int], Mesh],
    mesh: Mesh,
    t: int,
    check_self_intersection: bool,
    entry: dict[str, Any],
) -> tuple[Mesh, Deviation] | None:
    """One simplifier at `t` faces: the cleaned candidate and its deviation, or None (why in `entry`)."""
    try:
        v, f = decimate_normalized(run, mesh[0], mesh[1], t)
    except (ValueError, RuntimeError, MemoryError) as exc:  # the libraries' own failures
        entry["refused"] = f"failed: {exc}"
        return None
    v, f = _merged(v, f)
    v, f, cleaned = clean_for_brep(v, f)
    entry["faces"] = len(f)
    if cleaned.slivers:
        entry["slivers"] = {"found": cleaned.slivers, "collapsed": cleaned.collapsed, "flipped": cleaned.flipped}
    bad = _defect(v, f, check_self_intersection)
    if bad is not None:
        entry["refused"] = bad
        return None
    dev = hausdorff(mesh, (v, f))
    entry["deviation_share"] = dev.share
    return (v, f), dev


def simplify_closed(
    vertices: np.ndarray,
    faces: np.ndarray,
    target: int,
    *,
    check_self_intersection: bool = True,
    limit: float = DEVIATION_LIMIT,
    max_target: int = 20_000,
    simplifiers: list[tuple[str, Callable[[np.ndarray, np.ndarray, int], Mesh]]] | None = None,
) -> Simplified:
    """The first acceptable candidate (see the module doc) for a closed manifold mesh of > target faces.

    At each count the simplifiers are tried in turn until one candidate is closed; face counts grow from
    `target` by next_target from its deviation (by 1.25x after counts where no candidate was closed)
    up to `max_target` (or `target` when larger).  When no closed candidate stays within `limit`, the full
    mesh is returned if it has at most `max_target` faces, else the closest closed candidate (its deviation
    says by how much it misses); the full mesh also when no candidate was closed at all."""
    simplifiers = SIMPLIFIERS if simplifiers is None else simplifiers
    attempts: list[dict[str, Any]] = []
    best: Simplified | None = None
    cap, t, counts = max(max_target, int(target)), int(target), 0
    while t < len(faces):
        counts += 1
        closest: float | None = None  # the deviation of the closed candidate at this count
        for name, run in simplifiers:
            entry: dict[str, Any] = {"method": name, "target": t}
            attempts.append(entry)
            got = _candidate(run, (vertices, faces), t, check_self_intersection, entry)
            if got is None:
                continue
            (v, f), dev = got
            if dev.share <= limit:
                why = f"face count {t}, the first of {counts} tried within {100 * limit:.2f} %"
                return Simplified(v, f, name, t, dev, why, attempts)
            entry["refused"] = f"deviation {100 * dev.share:.3f} % > {100 * limit:.2f} %"
            closest = dev.share
            if best is None or best.deviation is None or dev.share < best.deviation.share:
                best = Simplified(v, f, name, t, dev, "", attempts)
            break  # the fallbacks are for broken candidates: more faces, not another simplifier, cut deviation
        if t >= cap:
            break
        t = next_target(t, closest, limit, cap) if closest is not None else min(math.ceil(1.25 * t), cap)
    if best is not None and best.deviation is not None and len(faces) > max_target:
        best.reason = (
            f"no closed candidate within {100 * limit:.2f} % up to the cap of {cap} faces; the closest "
            f"({100 * best.deviation.share:.3f} %, face count {best.target}) is used"
        )
        return best
    attempts.append({"method": "full mesh", "target": len(faces), "faces": len(faces)})
    why = f"no closed candidate within {100 * limit:.2f} % below {len(faces)} faces: the full mesh is exact"
    return Simplified(vertices, faces, "full mesh", len(faces), None, why, attempts)
