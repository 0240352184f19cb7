"""Plain-data preparation for rendering: tessellated parts, colours, bounds, motion scale (mm)."""

from __future__ import annotations

import numpy as np

from core.colours import part_colour
from core.errors import InputError
from core.geometry.tessellation import PartMesh, triangulate


def part_color(solid, index: int) -> tuple[float, float, float]:
    """The solid's own colour (build123d `.color`) or a palette colour by part index."""
    c = getattr(solid, "color", None)
    if c is not None:
        rgba = tuple(c.to_tuple()) if hasattr(c, "to_tuple") else tuple(c)
        return float(rgba[0]), float(rgba[1]), float(rgba[2])
    return part_colour(index)


def assembly_diagonal(solids) -> float:
    """Bounding-box diagonal of all solids (or PartMeshes) together (mm)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for s in solids:
        if isinstance(s, PartMesh):
            lo, hi = np.minimum(lo, s.vertices.min(0)), np.maximum(hi, s.vertices.max(0))
            continue
        bb = s.bounding_box()
        lo = np.minimum(lo, tuple(bb.min))
        hi = np.maximum(hi, tuple(bb.max))
    return float(np.linalg.norm(hi - lo))


def tessellate_parts(solids, rel_tolerance: float = 1.5e-3, angular_tolerance: float = 0.25) -> list[PartMesh]:
    """Triangulate each solid with a linear tolerance relative to the assembly size.

    Items that are already PartMeshes pass through, so one tessellation can serve several pictures.
    """
    solids = list(solids)
    if not solids:
        raise InputError("nothing to render: the assembly has no parts")
    if all(isinstance(s, PartMesh) for s in solids):
        return solids
    tol = rel_tolerance * assembly_diagonal(solids)
    out = []
    for k, s in enumerate(solids):
        verts, tris, owner = triangulate(s, tol, angular_tolerance)
        if not len(tris):
            raise InputError(f"part {k + 1} has no faces to draw (empty solid); check the input file")
        label = getattr(s, "label", "") or f"part {k + 1}"
        out.append(PartMesh(verts, tris, owner, color=part_color(s, k), label=label))
    return out


def check_translations(translations, n_parts: int) -> np.ndarray:
    """(K, 3) translation per part, mm per unit of motion."""
    t = np.asarray(translations, dtype=float)
    if t.ndim != 2 or t.shape[1] != 3:
        raise InputError(f"translations must be one [x, y, z] per part, got shape {t.shape}")
    if len(t) != n_parts:
        raise InputError(f"{len(t)} translation vectors for {n_parts} parts; give one per part, in part order")
    if not np.all(np.isfinite(t)):
        raise InputError("translations contain NaN or infinite values")
    if np.max(np.linalg.norm(t, axis=1)) == 0.0:
        raise InputError("every translation is zero: nothing moves, so there is nothing to explode")
    return t


def explode_scale(translations: np.ndarray, diagonal: float, fraction: float) -> float:
    """Motion parameter s that moves the fastest part by fraction * diagonal."""
    return fraction * diagonal / float(np.max(np.linalg.norm(translations, axis=1)))


def extent_along(mesh: PartMesh, origin, direction) -> float:
    """How far the part reaches from `origin` along unit `direction` (mm, >= 0)."""
    return max(0.0, float(np.max((mesh.vertices - origin) @ direction)))


def choose_view(translations, default=(0.9, -1.25, 0.75)) -> np.ndarray:
    """A viewing direction (towards the camera) from which every part's motion shows well.

    Candidates are 3/4 views from above (elevation 15..70 degrees, every 15 degrees of azimuth); the
    score is the worst part's motion length seen on screen (|t perpendicular to the view| / |t|), with a
    penalty for motions pointing away from the camera (their arrows hide behind the part), capped at
    "good enough" so that among good views the one nearest the default 3/4 view wins (views along a
    coordinate axis make boxes look flat).
    """
    t = np.asarray(translations, float)
    t = t[np.linalg.norm(t, axis=1) > 0]
    d0 = np.asarray(default, float) / np.linalg.norm(default)
    if len(t) == 0:
        return d0
    u = t / np.linalg.norm(t, axis=1)[:, None]
    best, best_score = d0, -np.inf
    candidates = [d0]
    for elev in np.radians([15.0, 25.0, 35.0, 50.0, 60.0, 70.0]):
        for az in np.radians(np.arange(0.0, 360.0, 15.0)):
            candidates.append(np.array([np.cos(elev) * np.cos(az), np.cos(elev) * np.sin(az), np.sin(elev)]))
    for d in candidates:
        along = u @ d
        seen = np.sqrt(np.clip(1.0 - along**2, 0.0, 1.0))
        worst = float(np.min(seen - 0.25 * np.clip(-along, 0.0, None)))
        score = min(worst, 0.5) + 0.1 * float(d @ d0)
        if score > best_score + 1e-12:
            best, best_score = d, score
    return best
