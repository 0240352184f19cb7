"""Thin material: the wall-thickness measure and the rule (issue 10 item 2; docs/design.md,
"Thin material: the measure and the rule").  Lengths in mm, shares are fractions of surface area.

The measure: the wall thickness at a surface point is the distance along the INWARD normal to the
part's opposite surface.  Points are drawn area-weighted from a fine tessellation of each part
(deterministic seed); each point takes the normal of its own triangle, hence of its own B-rep face,
also beside the face's edges.  The ray is cast against the same tessellation (vectorised
Moller-Trumbore).  Only whether a wall is thinner than tau matters, so rays are cut at tau: a
triangle can be hit only if it comes within tau of the point, which a KD-tree of the points finds
(the rays then meet a few triangles each instead of all of them).

The rule: per part, the share of sampled area thinner than tau may exceed the input's own share
(same sampler, on the input shape) by at most MAX_EXCESS (2 percentage points: room for the strips
along acute edges, which the dihedral rule keeps short).
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from core.errors import InputError

TAU_RATIO = 0.02  # default tau: 2 % of the bounding-box diagonal (the paper's fabrication limit)
MAX_EXCESS = 0.02  # a part's thin share may exceed the input's by 2 percentage points
DEFAULT_SAMPLES = 2000  # per part: the share's standard error is <= 1.1 percentage points (0.5 at 5 %)
MAX_SPOTS = 5  # representative places reported per part


# a design failure's reason when the rule refused parts: "thin material: part 2: ..." or
# "thin material (predicted on a mesh split, before the B-rep): part 2: ..."
_REFUSAL = re.compile(r"thin material(?: \([^)]*\))?: part ")


def refused_by_thin_rule(reason: str) -> bool:
    """Whether a failed design's reason says the rule refused parts (lowering tau or allowing thin
    material would change the outcome)."""
    return bool(_REFUSAL.search(reason))


class ThicknessInputError(InputError):
    """A bad minimal thickness (tau) or sampling option."""


def default_tau(diagonal: float) -> float:
    """tau (mm) for a shape whose bounding-box diagonal is `diagonal` mm."""
    return TAU_RATIO * float(diagonal)


def check_min_thickness(value, diagonal: float) -> float:
    """A user's --min-thickness / min_thickness= (mm), validated against the shape's diagonal (mm)."""
    try:
        tau = float(value)
    except (TypeError, ValueError):
        raise ThicknessInputError(f"--min-thickness must be a number of mm, got {value!r}") from None
    if not math.isfinite(tau) or tau <= 0 or tau >= diagonal:
        raise ThicknessInputError(
            f"--min-thickness must be a finite length > 0 and below the shape's bounding-box "
            f"diagonal {diagonal:.4g} mm, got {value}; the default is 2 % of it "
            f"({default_tau(diagonal):.4g} mm)"
        )
    return tau


# ------------------------------------------------------------------------------------------ the measure


def surface_samples(
    vertices: np.ndarray, triangles: np.ndarray, n: int, seed: int
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """n points drawn uniformly by area on the triangles (outward-oriented), their outward unit
    normals (each its own triangle's), the total area (mm^2) and each point's triangle index."""
    tri = vertices[triangles]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    keep = np.flatnonzero(area > 0)
    tri, cross, area = tri[keep], cross[keep], area[keep]
    if not len(tri):
        raise ValueError("the surface has no triangles of positive area")
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(tri), size=n, replace=True, p=area / area.sum())
    r = rng.random((n, 2))
    flip = r.sum(axis=1) > 1  # reflect the unit square's far half into the triangle
    r[flip] = 1 - r[flip]
    t = tri[pick]
    pts = t[:, 0] + r[:, :1] * (t[:, 1] - t[:, 0]) + r[:, 1:] * (t[:, 2] - t[:, 0])
    nrm = cross[pick] / (2 * area[pick])[:, None]
    return pts, nrm, float(area.sum()), keep[pick]


def _moller_trumbore(o: np.ndarray, d: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Ray parameter of each ray o + t d against its triangle (rows pair up), inf on a miss."""
    v0 = tri[:, 0]
    e1, e2 = tri[:, 1] - v0, tri[:, 2] - v0
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", p, e1)
    ok = np.abs(det) > 1e-12 * np.einsum("ij,ij->i", e1, e1)
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = o - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = np.einsum("ij,ij->i", d, q) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    return np.where(ok & (u >= 0) & (v >= 0) & (u + v <= 1), t, np.inf)


def _candidate_pairs(
    points: np.ndarray, normals: np.ndarray, tri: np.ndarray, cap: float
) -> tuple[np.ndarray, np.ndarray]:
    """(ray, triangle) pairs that may meet within (0, cap): every true hit is among them.

    The ray from p along -n, cap long, lies within cap / 2 of its midpoint m = p - n cap / 2, and
    a triangle within r of its centroid c; they can meet only if |m - c| <= r + cap / 2: one
    KD-tree query with each triangle's own r.  Large triangles (planar faces: few, but near most
    points) instead pass a plane test: the ray meets the triangle's plane at t in (0, cap)."""
    centre = tri.mean(axis=1)
    radius = np.linalg.norm(tri - centre[:, None], axis=2).max(axis=1)
    large = radius > 4 * cap
    small = np.flatnonzero(~large)
    near = cKDTree(points - 0.5 * cap * normals).query_ball_point(centre[small], radius[small] + 0.5 * cap)
    count = np.fromiter(map(len, near), np.intp, len(near))
    rays = [np.fromiter(itertools.chain.from_iterable(near), np.intp, int(count.sum()))]
    tris = [np.repeat(small, count)]
    big = np.flatnonzero(large)
    if len(big):
        n = np.cross(tri[big, 1] - tri[big, 0], tri[big, 2] - tri[big, 0])
        num = np.einsum("ij,ij->i", tri[big, 0], n)[None] - points @ n.T
        den = -(normals @ n.T)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        r, k = np.nonzero((np.abs(den) > 1e-12) & (t > 0) & (t < cap))
        rays.append(r)
        tris.append(big[k])
    return np.concatenate(rays), np.concatenate(tris)


def ray_thickness(
    points: np.ndarray, normals: np.ndarray, vertices: np.ndarray, triangles: np.ndarray, cap: float, skip: float = 0.0
) -> np.ndarray:
    """Distance (mm) from each point along -normal to the first triangle hit, inf when none is hit
    closer than cap.  Hits nearer than 1e-7 of the surface's size are the point's own face (or the
    edge it sits on); so are hits nearer than `skip` (mm: rays from another tessellation of it)."""
    tri = vertices[triangles]
    eps = max(skip, 1e-7 * float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))))
    ray, tid = _candidate_pairs(points, normals, tri, cap)
    # most pairs are neighbours on the point's own surface: the ray meets their plane at t <= 0
    nt = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    off = np.einsum("ij,ij->i", tri[:, 0], nt)
    n = nt[tid]
    num = off[tid] - np.einsum("ij,ij->i", points[ray], n)
    den = -np.einsum("ij,ij->i", normals[ray], n)
    keep = np.flatnonzero(num * np.sign(den) > eps * np.abs(den))
    ray, tid = ray[keep], tid[keep]
    out = np.full(len(points), np.inf)
    t = _moller_trumbore(points[ray], -normals[ray], tri[tid])
    hit = (t > eps) & (t < cap)
    np.minimum.at(out, ray[hit], t[hit])
    return out


@dataclass
class ThinSpot:
    """One place of thin material: its thinnest sampled point (mm), that thickness (mm), and the
    share of the part's area (fraction) thinner than tau within 5 tau of it."""

    point: list[float]
    thickness: float
    share: float

    def to_dict(self) -> dict:
        return {"point": [float(x) for x in self.point], "thickness": float(self.thickness), "share": float(self.share)}


@dataclass
class SurfaceThinness:
    """The measure on one closed surface: share (fraction of area) thinner than tau, the thinnest
    sampled wall (mm; None when no sample is thinner than tau), where the thin material is."""

    share: float
    min_thickness: float | None
    spots: list[ThinSpot]
    samples: int
    area: float

    def to_dict(self) -> dict:
        return {
            "share": float(self.share),
            "min_thickness": self.min_thickness,
            "spots": [s.to_dict() for s in self.spots],
            "samples": self.samples,
            "area": float(self.area),
        }


def surface_thinness(
    vertices: np.ndarray, triangles: np.ndarray, tau: float, samples: int = DEFAULT_SAMPLES, seed: int = 0
) -> SurfaceThinness:
    """The thin share of one watertight, outward-oriented triangulated surface (mm)."""
    return _measure(vertices, triangles, tau, samples, seed)[0]


def _measure(vertices: np.ndarray, triangles: np.ndarray, tau: float, samples: int, seed: int):
    """surface_thinness, and its thin samples: points, normals, triangle indices."""
    pts, nrm, area, tri = surface_samples(vertices, triangles, samples, seed)
    d = ray_thickness(pts, nrm, vertices, triangles, tau)
    thin = np.flatnonzero(d < tau)
    res = SurfaceThinness(
        share=len(thin) / samples,
        min_thickness=float(d[thin].min()) if len(thin) else None,
        spots=_spots(pts[thin], d[thin], samples, 5 * tau),
        samples=samples,
        area=area,
    )
    return res, pts[thin], nrm[thin], tri[thin]


def _spots(pts: np.ndarray, d: np.ndarray, n: int, reach: float) -> list[ThinSpot]:
    """Greedy clusters of thin samples: the thinnest left, with every thin sample within reach."""
    order = np.argsort(d, kind="stable")
    pts, d = pts[order], d[order]
    left = np.ones(len(d), dtype=bool)
    out = []
    while left.any() and len(out) < MAX_SPOTS:
        k = int(np.flatnonzero(left)[0])
        member = left & (np.linalg.norm(pts - pts[k], axis=1) <= reach)
        out.append(ThinSpot(pts[k].tolist(), float(d[k]), float(member.sum()) / n))
        left &= ~member
    return out


# ------------------------------------------------------------------------------------------ the rule


@dataclass
class PartThinness(SurfaceThinness):
    """SurfaceThinness of part `part` (1-based).  inherited: the share of its area that lies on the
    input's surface where the input itself is thinner than tau (no cut can thicken that); excess:
    share - max(input share, inherited)."""

    part: int = 0
    inherited: float = 0.0
    excess: float = 0.0

    def to_dict(self) -> dict:
        return {
            "part": self.part,
            **super().to_dict(),
            "inherited": float(self.inherited),
            "excess": float(self.excess),
        }


@dataclass
class ThinReport:
    """The thin-material rule on a set of parts (see the module doc).

    tau: mm; input_share, parts[i].share, parts[i].excess: fractions of area; max_excess: the rule's
    allowance (fraction).  ok: every part's excess <= max_excess."""

    tau: float
    input: SurfaceThinness
    parts: list[PartThinness]
    max_excess: float = MAX_EXCESS
    seed: int = 0
    method: str = field(default="area-weighted samples, inward rays against the tessellation, cut at tau")

    @property
    def input_share(self) -> float:
        return self.input.share

    @property
    def ok(self) -> bool:
        return all(p.excess <= self.max_excess for p in self.parts)

    @property
    def worst(self) -> PartThinness | None:
        """The part with the largest excess (None for no parts)."""
        return max(self.parts, key=lambda p: p.excess, default=None)

    @property
    def thin_parts(self) -> list[int]:
        """1-based numbers of the parts that break the rule."""
        return [p.part for p in self.parts if p.excess > self.max_excess]

    def describe(self, limit: int | None = None) -> str:
        """One line: where the thin material is, worst part first, at most `limit` parts (empty when
        the rule holds)."""
        bad = sorted((p for p in self.parts if p.excess > self.max_excess), key=lambda p: -p.excess)
        more = f"; {len(bad) - limit} more part(s)" if limit is not None and len(bad) > limit else ""
        return (
            "; ".join(
                f"part {p.part}: {100 * p.share:.1f} % of its area thinner than {self.tau:.3g} mm (input "
                f"{100 * self.input_share:.1f} %), min {p.min_thickness:.3g} mm near "
                f"{[round(x, 1) for x in p.spots[0].point]}"
                for p in bad[:limit]
            )
            + more
        )

    def to_dict(self) -> dict:
        worst = self.worst
        return {
            "ok": self.ok,
            "tau": float(self.tau),
            "input_share": float(self.input_share),
            "max_excess": float(self.max_excess),
            "thin_parts": self.thin_parts,
            "worst_part": worst.part if worst is not None else None,
            "worst_excess": float(worst.excess) if worst is not None else None,
            "where": self.describe(),
            "input": self.input.to_dict(),
            "parts": [p.to_dict() for p in self.parts],
            "seed": self.seed,
            "method": self.method,
        }


def input_thinness(
    shape,
    tau: float,
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
) -> tuple[SurfaceThinness, tuple[np.ndarray, np.ndarray, float]]:
    """The measure on the input shape (build123d Solid), tessellated at 1e-3 of its diagonal, and
    that tessellation (vertices, triangles, deflection mm); cached for the last few shapes, since
    every candidate of a design compares against the same input."""
    from core.geometry.tessellation import merged_tessellation

    key = (id(shape), float(tau), int(samples), int(seed))
    hit = _INPUT_CACHE.get(key)
    if hit is not None and hit[0] is shape:
        return hit[1], hit[2]
    defl = 1e-3 * shape.bounding_box(optimal=False).diagonal
    v, t, _ = merged_tessellation(shape, defl)
    res = surface_thinness(v, t, tau, samples, seed)
    if len(_INPUT_CACHE) >= 4:
        _INPUT_CACHE.pop(next(iter(_INPUT_CACHE)))
    _INPUT_CACHE[key] = (shape, res, (v, t, defl))  # the shape is kept so its id is not reused while cached
    return res, (v, t, defl)


_INPUT_CACHE: dict[tuple, tuple] = {}


def thin_material(
    parts,
    input_shape,
    tau: float | None = None,
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    meshes=None,
) -> ThinReport:
    """The thin-material rule on `parts` (build123d Solids) cut from `input_shape` (a Solid).

    tau: mm (default 2 % of the input's bounding-box diagonal).  samples: points per surface.
    meshes: optional tessellations of the parts, one per part, as objects with .vertices,
        .triangles and .face_ids (core.geometry.tessellation.PartMesh).
    A thin sample on the input's own surface (the cnc3 checker's rule, point by point:
    core.fabrication.input_faces.points_on_input) where the input is thinner than tau too (the same ray,
    cast against the input) counts as inherited: a part holding the input's thin ears is not blamed for them.
    """
    diag = float(input_shape.bounding_box(optimal=False).diagonal)
    tau = default_tau(diag) if tau is None else check_min_thickness(tau, diag)
    if isinstance(samples, bool) or int(samples) != samples or samples < 100:
        raise ThicknessInputError(f"samples must be a whole number >= 100 per part, got {samples!r}")
    from core.geometry.tessellation import merged_tessellation
    from core.geometry.topology import raw_faces

    defl = 1e-3 * max(p.bounding_box(optimal=False).diagonal for p in parts)
    surfaces = []
    for i, p in enumerate(parts):
        m = meshes[i] if meshes is not None else None
        if m is not None and m.face_ids is not None:
            v, t, owner = m.vertices, m.triangles, m.face_ids
        else:
            v, t, owner = merged_tessellation(p, defl)
        surfaces.append((v, t, _on_input_by_face(input_shape, raw_faces(p), np.asarray(owner))))
    return thin_rule(surfaces, input_shape, tau, samples=int(samples), seed=seed, deflection=defl)


OnInput = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (points (n, 3), triangles (n,)) -> on the input (n,)


def _on_input_by_face(input_shape, faces: list, owner: np.ndarray) -> OnInput:
    """The one source's answer for points of a part's triangles (owner: each triangle's face index)."""

    def on_input(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
        from core.fabrication.input_faces import points_on_input

        return points_on_input(input_surface(input_shape), faces, owner[tri], points)

    return on_input


def on_input_by_triangle(cut: np.ndarray) -> OnInput:
    """The answer from a mesh split's own flags: cut (m,) True for the triangles the cut made."""
    return lambda _points, tri: ~cut[tri]


def input_surface(shape):
    """The input's core.fabrication.input_faces.InputSurface at the cnc3 checker's tolerances, for the last shape
    asked (every candidate of a design asks about the same input)."""
    from core.fabrication import probes
    from core.fabrication.input_faces import InputSurface
    from core.fabrication.part_geometry import COS_TOL, LENGTH_TOL_REL
    from core.geometry.topology import raw_faces

    if _SURFACE_CACHE.get("shape") is not shape:
        tol = LENGTH_TOL_REL * probes.bbox_diagonal(shape.wrapped)
        _SURFACE_CACHE.update(shape=shape, surface=InputSurface(raw_faces(shape), tol, COS_TOL))
    return _SURFACE_CACHE["surface"]


_SURFACE_CACHE: dict = {}


def thin_rule(
    surfaces,
    input_shape,
    tau: float,
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    deflection: float = 0.0,
    max_excess: float = MAX_EXCESS,
) -> ThinReport:
    """The rule on parts given as triangulated surfaces (the one place it is computed).

    surfaces: per part (vertices (n, 3) mm, outward triangles (m, 3), on_input or None): on_input(points,
        triangles) says which thin samples lie on the input's own surface; such a sample where the input is
        thinner than tau too (the same ray, cast against the input) counts as inherited.
    deflection: mm, how far the surfaces may lie off the faces they share with the input.
    max_excess: the allowance (fraction); a pre-screen passes a larger one to decide only clear cases.
    """
    ref, (iv, it, idefl) = input_thinness(input_shape, tau, samples=int(samples), seed=seed)
    # a different seed per part: equal parts must not share one sampling pattern's luck
    measured = [_measure(v, t, tau, int(samples), seed + 1 + i) for i, (v, t, _) in enumerate(surfaces)]
    asked = [i for i, (_, _, on_input) in enumerate(surfaces) if on_input is not None]
    # the same rays cast against the input, all parts' thin samples at once (the cost is the input's
    # triangles, once); both tessellations may lie up to their deflections off the faces they share
    input_thin = _input_thin([measured[i][1:3] for i in asked], (iv, it), tau, 2 * (deflection + idefl))
    out = []
    for i, (s, pts, _, tri) in enumerate(measured):
        inherited = 0.0
        both = input_thin[asked.index(i)] if i in asked else np.zeros(0, dtype=np.intp)
        if len(both):
            # only where the input is as thin does it matter whether a sample is on its surface (the costly
            # question, design.md 7): each ray's answer is its own, so the count is the same
            on_input = surfaces[i][2]
            inherited = float(np.sum(np.asarray(on_input(pts[both], tri[both]), dtype=bool))) / samples
        out.append(
            PartThinness(
                s.share,
                s.min_thickness,
                s.spots,
                s.samples,
                s.area,
                part=i + 1,
                inherited=inherited,
                excess=s.share - max(ref.share, inherited),
            )
        )
    return ThinReport(tau=tau, input=ref, parts=out, max_excess=max_excess, seed=seed)


def _input_thin(thin: list, input_mesh: tuple[np.ndarray, np.ndarray], tau: float, skip: float) -> list[np.ndarray]:
    """Per (points, normals) of thin samples: the indices of those whose ray is thinner than tau in the input."""
    counts = [len(p) for p, _ in thin]
    if not sum(counts):
        return [np.zeros(0, dtype=np.intp) for _ in thin]
    pts = np.vstack([p for p, _ in thin])
    nrm = np.vstack([n for _, n in thin])
    d_in = ray_thickness(pts, nrm, *input_mesh, tau, skip=skip)
    return [np.flatnonzero(d) for d in np.split(d_in < tau, np.cumsum(counts)[:-1])]
