"""Remove sliver triangles from a closed 2-manifold mesh, keeping it closed and manifold.

Quadric decimation leaves a few triangles of almost zero area (heights of 1e-7 mm on a 100 mm model).
OCCT's mesh-to-B-rep conversion (BRepBuilderAPI_MakeShapeOnMesh) skips them, which leaves a hole in the
shell, and the booleans of the realization dislike them too.  A triangle is a *sliver* when its height over
its longest edge is below `height_tol` (an absolute length, mm) or below SLIVER_RATIO of that edge (within
0.006 degrees of flat).  Two local operations remove one, each by a change of at most that height:

* a *needle* (its shortest edge is shorter than `edge_tol`, or than NEEDLE_SHARE of the longest edge):
  collapse the shortest edge to its midpoint, which deletes the two triangles on it;
* a *cap* (a vertex lies almost on the opposite long edge): flip that long edge with the neighbour across it.

An operation is done only when the surface stays a closed 2-manifold (edge collapse: the link condition;
flip: the new edge does not exist yet) and no remaining triangle turns over (its normal keeps its side).
Lengths in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SLIVER_RATIO = 1e-4  # height / longest edge below this is a sliver whatever the size
HEIGHT_SHARE = 1e-6  # of the bounding-box diagonal: lower triangles are slivers (0.1 um on 100 mm)
NEEDLE_SHARE = 0.05  # shortest edge below this share of the longest: collapse it (else flip the long edge)
MAX_PASSES = 8  # a flip can leave a new sliver next to it: a few passes settle it


@dataclass
class CleanReport:
    """What remove_slivers did: slivers found, edges collapsed, edges flipped, slivers left (could not fix)."""

    slivers: int = 0
    collapsed: int = 0
    flipped: int = 0
    left: int = 0


def sliver_mask(v: np.ndarray, f: np.ndarray, height_tol: float) -> np.ndarray:
    """Per triangle: is its height over its longest edge below height_tol mm or SLIVER_RATIO of that edge?"""
    t = v[f]
    longest = np.linalg.norm(t - np.roll(t, -1, axis=1), axis=2).max(axis=1)
    area2 = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    return area2 < np.maximum(height_tol, SLIVER_RATIO * longest) * longest


class _Surface:
    """Triangles with a vertex -> triangles index, edited in place (dead triangles marked)."""

    def __init__(self, v: np.ndarray, f: np.ndarray):
        self.v = np.array(v, dtype=float)
        self.f = np.array(f, dtype=np.int64)
        self.alive = np.ones(len(f), dtype=bool)
        self.vf: list[set[int]] = [set() for _ in range(len(v))]
        for i, tri in enumerate(self.f.tolist()):
            for x in tri:
                self.vf[x].add(i)

    def normal(self, tri) -> np.ndarray:
        """Twice the area times the unit normal (written out: np.cross costs 0.5 ms per call here)."""
        a, b, c = self.v[tri[0]], self.v[tri[1]], self.v[tri[2]]
        u, w = b - a, c - a
        return np.array([u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]])

    def edge_faces(self, a: int, b: int) -> list[int]:
        return sorted(self.vf[a] & self.vf[b])

    def neighbours(self, a: int) -> set[int]:
        return {x for i in self.vf[a] for x in self.f[i].tolist()} - {a}

    def collapse(self, a: int, b: int) -> bool:
        """Merge b into a at the edge's midpoint; False (nothing changed) if that would break the surface."""
        shared = self.edge_faces(a, b)
        if len(shared) != 2:
            return False
        opposite = {x for i in shared for x in self.f[i].tolist()} - {a, b}
        if self.neighbours(a) & self.neighbours(b) != opposite:  # link condition: else a fold or pinch
            return False
        mid = 0.5 * (self.v[a] + self.v[b])
        moved = (self.vf[a] | self.vf[b]) - set(shared)
        before = {i: self.normal(self.f[i]) for i in moved}
        old_a, old_b = self.v[a].copy(), self.v[b].copy()
        self.v[a] = self.v[b] = mid
        for i in moved:
            tri = np.where(self.f[i] == b, a, self.f[i])
            if np.dot(self.normal(tri), before[i]) <= 0:  # a triangle would turn over
                self.v[a], self.v[b] = old_a, old_b
                return False
        for i in shared:
            self.alive[i] = False
            for x in self.f[i].tolist():
                self.vf[x].discard(i)
        for i in self.vf[b]:
            self.f[i] = np.where(self.f[i] == b, a, self.f[i])
            self.vf[a].add(i)
        self.vf[b] = set()
        return True

    def flip(self, a: int, b: int) -> bool:
        """Replace edge a-b by the edge between the two opposite vertices; False if that breaks the surface."""
        shared = self.edge_faces(a, b)
        if len(shared) != 2:
            return False
        i, j = shared
        ti, tj = self.f[i].tolist(), self.f[j].tolist()
        c = next(x for x in ti if x not in (a, b))
        d = next(x for x in tj if x not in (a, b))
        if c == d or d in self.neighbours(c):  # the new edge exists already: non-manifold
            return False
        # keep each triangle's winding: in ti the edge runs x -> y, so ti = (x, y, c) cyclically
        k = ti.index(c)
        x, y = ti[(k + 1) % 3], ti[(k + 2) % 3]
        n1, n2 = (x, d, c), (d, y, c)
        ref = self.normal(ti) + self.normal(tj)
        if np.dot(self.normal(n1), ref) <= 0 or np.dot(self.normal(n2), ref) <= 0:
            return False
        for t, new in ((i, n1), (j, n2)):
            for q in self.f[t].tolist():
                self.vf[q].discard(t)
            self.f[t] = new
            for q in new:
                self.vf[q].add(t)
        return True

    def fix(self, i: int, height_tol: float, edge_tol: float) -> str | None:
        """Try to remove sliver i: "collapsed", "flipped" or None."""
        tri = self.f[i].tolist()
        p = self.v[tri]
        lengths = np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1)  # edge k runs tri[k] -> tri[k+1]
        ks, kl = int(np.argmin(lengths)), int(np.argmax(lengths))
        short = (tri[ks], tri[(ks + 1) % 3])
        long_ = (tri[kl], tri[(kl + 1) % 3])
        order = [("collapsed", short), ("flipped", long_)]
        if lengths[ks] > max(edge_tol, NEEDLE_SHARE * lengths[kl]):
            order.reverse()  # a cap: its vertex lies inside the long edge, flip that first
        for what, (a, b) in order:
            if self.collapse(a, b) if what == "collapsed" else self.flip(a, b):
                return what
        return None

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        f = self.f[self.alive]
        used = np.zeros(len(self.v), dtype=bool)
        used[f.ravel()] = True
        remap = np.cumsum(used) - 1
        return self.v[used], remap[f]


def remove_slivers(
    v: np.ndarray, f: np.ndarray, height_tol: float, edge_tol: float | None = None
) -> tuple[np.ndarray, np.ndarray, CleanReport]:
    """The mesh with its slivers removed (see the module doc), and what was done.

    height_tol: mm, a triangle lower than this over its longest edge is a sliver; edge_tol: mm, a shorter
    shortest edge is collapsed (default 10 * height_tol).  Slivers that no operation can remove stay (the
    report counts them; the caller decides)."""
    edge_tol = 10.0 * height_tol if edge_tol is None else edge_tol
    report = CleanReport()
    bad = np.flatnonzero(sliver_mask(v, f, height_tol))
    report.slivers = len(bad)
    if not len(bad):
        return v, f, report
    s = _Surface(v, f)
    for _ in range(MAX_PASSES):
        done = 0
        for i in bad:
            if s.alive[i] and sliver_mask(s.v, s.f[i : i + 1], height_tol)[0]:
                what = s.fix(int(i), height_tol, edge_tol)
                if what == "collapsed":
                    report.collapsed += 1
                elif what == "flipped":
                    report.flipped += 1
                done += what is not None
        bad = np.flatnonzero(s.alive & sliver_mask(s.v, s.f, height_tol))
        if not len(bad) or not done:
            break
    report.left = len(bad)
    out_v, out_f = s.result()
    return out_v, out_f, report


def height_tolerance(v: np.ndarray, f: np.ndarray) -> float:
    """The sliver height for this mesh: HEIGHT_SHARE of its bounding-box diagonal, mm."""
    return HEIGHT_SHARE * float(np.linalg.norm(np.ptp(v[np.unique(f)], axis=0)))


def clean_for_brep(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray, CleanReport]:
    """remove_slivers at the height_tolerance of the mesh: the surface the B-rep conversion is given."""
    return remove_slivers(v, f, height_tolerance(v, f))
