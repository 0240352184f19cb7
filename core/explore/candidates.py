"""Candidates of an exploration: one complete design each (directions, seed, teeth per pair, process).

Direction sets, for each part count K, in this order (so that a small budget already sees every kind):
  1. the built-in presets with K directions (planar3, tetra4, octa6; sphereK for every K);
  2. for members: their axes (core.joints), then neighbouring sets (the axes tilted by `NEIGHBOUR_DEG`);
  3. random rotations of the presets, and random well-spread sets, alternating.
Each set is then combined with the seeds and teeth-per-pair counts (`max_faces` of core.design), the
first seed and count first.  Generation is deterministic for a given `rng_seed`, so a resumed run finds
the same candidates; a candidate's id is a hash of its parameters (`candidate_id`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from itertools import islice
from typing import Any, Iterator

import numpy as np

from core.errors import InputError

NEIGHBOUR_DEG = 12.0  # tilt of a member axis in a neighbouring set (degrees)
SPREAD_DRAWS = 64  # random draws per well-spread set; the best-spread one is kept
MIN_SPREAD_DEG = 25.0  # a random set whose closest two directions are nearer than this is not used
MIN_FACET_DEG = 8.0  # hull facets nearer coplanar than this leave the contact graph flexible (presets.py)
ID_DECIMALS = 9  # directions are rounded to this many decimals before hashing


@dataclass(frozen=True)
class Candidate:
    """One complete design to run.

    directions: (K, 3) unit vectors, part order; source: how they were made ("preset tetra4",
    "rotation 2 of octa6", "random 3", "members", "members tilt 1"); seed: the kinematic search's seed;
    max_faces: teeth per neighbouring pair (core.design's teeth_per_pair; the name stays, it is in the ids
    and tables of earlier runs); options: the design options common to the run
    (process, tool_radius, up, clearance, ...), part of the id.
    """

    directions: tuple[tuple[float, float, float], ...]
    source: str
    seed: int
    max_faces: int
    options: tuple[tuple[str, Any], ...] = field(default=())

    @property
    def parts(self) -> int:
        return len(self.directions)

    @property
    def id(self) -> str:
        return candidate_id(self.params())

    def params(self) -> dict[str, Any]:
        """The parameters that define the candidate (and its id): JSON-ready."""
        return {
            "parts": self.parts,
            "directions": [[round(float(x), ID_DECIMALS) + 0.0 for x in d] for d in self.directions],
            "seed": int(self.seed),
            "max_faces": int(self.max_faces),
            **dict(self.options),
        }

    def design_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of core.design for this candidate (the shape aside)."""
        return {
            "directions": [list(d) for d in self.directions],
            "seed": int(self.seed),
            "teeth_per_pair": int(self.max_faces),
            **dict(self.options),
        }


def candidate_id(params: dict[str, Any]) -> str:
    """Stable id of a candidate: the first 16 hex digits of the SHA-256 of its canonical JSON parameters."""
    text = json.dumps(params, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _unit(d: np.ndarray) -> np.ndarray:
    """Rows scaled to length 1; a zero row (a held part) stays zero."""
    n = np.linalg.norm(d, axis=1, keepdims=True)
    return np.divide(d, n, out=np.zeros_like(d, dtype=float), where=n > 0)


def min_angle_deg(d: np.ndarray) -> float:
    """Smallest angle (degrees) between two directions of the set."""
    u = _unit(np.asarray(d, float))
    u = u[np.linalg.norm(u, axis=1) > 0]  # a held part has no direction to be near
    c = np.clip(u @ u.T, -1.0, 1.0)
    np.fill_diagonal(c, -1.0)
    return float(np.degrees(np.arccos(c.max())))


def _usable(d: np.ndarray) -> bool:
    """A set worth a design: well spread and, for K >= 4, no near-coplanar hull facets (flexible graph)."""
    from core.kinematic_design.presets import min_facet_angle

    if min_angle_deg(d) < MIN_SPREAD_DEG:
        return False
    if len(d) >= 4:
        try:
            return min_facet_angle(d) >= np.radians(MIN_FACET_DEG)
        except Exception:  # scipy's QhullError: the set is degenerate (all coplanar), not usable as a hull
            return False
    return True


def random_spread(k: int, rng: np.random.Generator) -> np.ndarray:
    """k random unit vectors, the best spread (largest smallest angle) of SPREAD_DRAWS draws."""
    best, best_angle = None, -1.0
    for _ in range(SPREAD_DRAWS):
        d = _unit(rng.normal(size=(k, 3)))
        a = min_angle_deg(d)
        if a > best_angle and (k < 4 or _usable(d)):
            best, best_angle = d, a
    if best is None:
        raise InputError(f"found no well-spread random set of {k} directions; use fewer parts")
    return best


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random 3x3 rotation matrix."""
    from scipy.spatial.transform import Rotation

    return Rotation.random(random_state=rng).as_matrix()


def preset_sets(k: int) -> list[tuple[str, np.ndarray]]:
    """The built-in presets with k directions, without repeats."""
    from core.kinematic_design.presets import preset_directions

    names = {3: ["planar3"], 4: ["tetra4"], 6: ["octa6"]}.get(k, []) + [f"sphere{k}"]
    out: list[tuple[str, np.ndarray]] = []
    for name in names:
        d = _unit(preset_directions(name))
        if not any(np.allclose(d, e) for _, e in out):
            out.append((f"preset {name}", d))
    return out


def tilted(axes: np.ndarray, rng: np.random.Generator, degrees: float = NEIGHBOUR_DEG) -> np.ndarray:
    """Each axis turned by `degrees` about a random axis perpendicular to it (a neighbouring set); a held
    member (zero axis) stays held."""
    out = []
    for a in _unit(np.asarray(axes, float)):
        if not a.any():
            out.append(a)
            continue
        p = np.cross(a, rng.normal(size=3))
        p /= np.linalg.norm(p)
        t = np.radians(degrees)
        out.append(np.cos(t) * a + np.sin(t) * p)
    return np.array(out)


def direction_sets(
    k: int, rng: np.random.Generator, member_axes: np.ndarray | None = None
) -> Iterator[tuple[str, np.ndarray]]:
    """Direction sets for k parts (module docstring order), endless: presets, member sets, then random ones."""
    if member_axes is not None:
        yield "members", _unit(np.asarray(member_axes, float))
        n = 0
        while True:  # members fix the part count: only neighbouring sets of their axes
            n += 1
            d = tilted(member_axes, rng)
            if _usable(d):
                yield f"members tilt {n}", d
    presets = preset_sets(k)
    yield from presets
    n = 0
    while True:
        n += 1
        name, base = presets[(n - 1) % len(presets)]
        yield f"rotation {n} of {name.split()[-1]}", base @ random_rotation(rng).T
        yield f"random {n}", random_spread(k, rng)


def generate(
    parts: list[int],
    budget: int,
    *,
    seeds: list[int] | None = None,
    max_faces: list[int] | None = None,
    options: dict[str, Any] | None = None,
    member_axes: np.ndarray | None = None,
    rng_seed: int = 0,
) -> list[Candidate]:
    """The first `budget` distinct candidates over the part counts (round robin over K).

    Every direction set is tried with the first seed and teeth count before any set gets a second
    one: the sets come in rounds, and in round r a set is paired with the r-th (seed, max_faces) combination.
    """
    seeds = list(seeds or [0])
    max_faces = list(max_faces or [3])
    combos = [(s, m) for s in seeds for m in max_faces]
    opts = tuple(sorted((options or {}).items()))
    rng = np.random.default_rng(rng_seed)
    streams = [direction_sets(k, rng, member_axes) for k in parts]
    seen: dict[str, Candidate] = {}
    sets: list[list[tuple[str, np.ndarray]]] = [[] for _ in parts]
    # sets per K needed: enough that len(sets) * len(combos) covers the budget
    per_k = -(-budget // (len(parts) * len(combos))) + 1
    for i, stream in enumerate(streams):
        sets[i] = list(islice(stream, per_k))
    for seed, mf in combos:
        for j in range(per_k):
            for i in range(len(parts)):
                source, d = sets[i][j]
                dirs = tuple((float(v[0]), float(v[1]), float(v[2])) for v in d)
                c = Candidate(dirs, source, seed, mf, opts)
                seen.setdefault(c.id, c)
                if len(seen) >= budget:
                    return list(seen.values())
    return list(seen.values())
