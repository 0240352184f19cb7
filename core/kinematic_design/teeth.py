"""Teeth geometry for the kinematic search: pair frames, slab-fitted teeth, proxy points, contacts.

A tooth of pair (i, j) is described in the search by seven numbers
(side, phi, rho, theta, half_u, half_v, depth):

* side 0: owned by i, swept along w = -n_ij into F_j;  side 1: owned by j, swept along w = +n_ij into F_i.
* phi: position along the boundary arc gamma_ij (the direction r(phi) = cos(phi) u + sin(phi) v in Pi_ij),
  rho: distance of the rectangle's centre from C along r(phi)  -- together the paper's "centre on gamma_ij";
* theta: the rectangle's in-plane angle (axis_u = cos(theta) r + sin(theta) n x r)  -- the paper's theta;
* half_u, half_v, depth: the extents (mm)  -- the paper's l0, l1 and the offset.

Fitting (all vectorized over many teeth):
* the base rectangle is shrunk (never grown) so its corners stay >= tau from every other cone plane
  of the non-owner (the junction rays where three parts meet stay plain cone faces);
* the depth is clipped to the half slab of the non-owner: for a base corner b and every other plane
  Pi_qk of the non-owner q, s <= (g_k(b) - tau) / (1 - w . m_qk)  (docs/design.md 4.2, "The medial slab"), so all 8
  vertices lie in the half slab with margin tau (exact, the prism being convex);
* the 8 prism vertices must be >= tau inside the shape and the 16 proxy corners >= tau / 2 inside:
  every proxy corner is then a genuine point of the realized contact between owner and non-owner.

Proxies: each of the 4 side walls carries one rectangular patch, inset by PROXY_INSET of each extent;
its 4 corners are point contacts with the wall's inward normal (from the non-owner into the owner).
The walls contain n_ij, so these rows are sliding under the target motion; one tooth alone is a
prismatic joint (pair rank 5), the basis of the per-pair decoupling in the search.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from core.kinematic_design.sd_grid import SignedDistanceGrid
from core.kinematics.contact_set import PointContacts
from core.model.cones import ConePartition, boundary_arc
from core.model.interface import InterfaceModel, PairInterface, ReferenceSphere, Tooth
from core.model.shape_probe import ShapeProbe

PROXY_INSET = 0.05
# teeth of one pair keep SEPARATION x the pair's margin apart: the realization measures that gap
# against its own tau (from the B-rep bounding box, ~0.05 % longer than the probe's) without slack
SEPARATION = 1.02
PROXY_GRID = 5  # in-shape proxies: grid per wall (see wall_proxies_in_shape)
_SIGNS = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], dtype=float)  # Tooth.vertices order


@dataclass
class PairFrame:
    """Geometry of one neighbouring pair (i < j) used by the search."""

    index: int
    i: int
    j: int
    normal: np.ndarray  # n_ij, F_i on the + side
    u: np.ndarray
    v: np.ndarray
    phi0: float
    phi1: float
    phis: np.ndarray  # sample angles along the arc
    length: float  # characteristic size of the pair: the median distance from C to the
    # shape's surface along r(phi) at those angles (mm)
    intervals: list = None  # per angle: (m, 2) array of [rho_in, rho_out] where the ray is inside the shape


@dataclass
class TeethBatch:
    """Many candidate teeth at once (arrays of length S)."""

    pair: np.ndarray
    side: np.ndarray
    center: np.ndarray  # (S, 3)
    axis_u: np.ndarray  # (S, 3)
    axis_v: np.ndarray  # (S, 3)
    sweep: np.ndarray  # (S, 3) unit, into the non-owner's cone
    half_u: np.ndarray
    half_v: np.ndarray
    depth: np.ndarray
    ok: np.ndarray  # bool: fits the slab (and, after check_shape, the shape)
    violation: np.ndarray  # >= 0, how far from fitting (mm), for graded penalties

    def __len__(self) -> int:
        return len(self.pair)

    def take(self, idx) -> "TeethBatch":
        idx = np.asarray(idx)
        return TeethBatch(*(getattr(self, f)[idx] for f in self.__dataclass_fields__))


def ray_intervals(probe: ShapeProbe, origin: np.ndarray, dirs: np.ndarray) -> list[np.ndarray]:
    """Per unit direction, the [rho_in, rho_out] intervals (mm) where the ray from origin is inside the shape.

    Marched at half a voxel of the probe (so intervals are accurate to about 2 % of the diagonal);
    the tooth fit and shape test that follow are exact, so this only guides sampling.
    """
    lo, hi = probe.bbox
    step = 0.5 * probe.diagonal / 40.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(dirs > 0, (hi - origin) / dirs, np.where(dirs < 0, (lo - origin) / dirs, np.inf))
    t_max = np.nan_to_num(t1.min(axis=1), posinf=probe.diagonal)
    ts = np.arange(0.0, float(t_max.max()) + step, step)
    pts = origin + ts[None, :, None] * dirs[:, None, :]
    inside = probe.signed_distance(pts.reshape(-1, 3), cap=step).reshape(len(dirs), len(ts)) < 0
    out = []
    for r in range(len(dirs)):
        row = np.concatenate([[False], inside[r] & (ts <= t_max[r]), [False]])
        edges = np.flatnonzero(np.diff(row.astype(int)))
        starts, ends = edges[0::2], edges[1::2] - 1
        out.append(np.column_stack([ts[starts], ts[ends]]) if len(starts) else np.zeros((0, 2)))
    return out


class DesignContext:
    """Everything fixed during the search: shape probe, partition, sphere, margins, pair frames."""

    def __init__(
        self, probe: ShapeProbe, partition: ConePartition, sphere: ReferenceSphere, tau: float, n_arc_samples: int = 9
    ) -> None:
        self.probe = probe
        self.partition = partition
        self.sphere = sphere
        self.center = sphere.center
        self.tau_nominal = float(tau)
        self.length = float(sphere.radius)  # characteristic length for conditioning
        self.centre_in_hole = not bool(probe.contains(np.asarray(sphere.center, dtype=float)[None])[0])
        self.n_parts = partition.n_parts
        d = partition.directions
        frames = []
        for idx, (i, j) in enumerate(partition.pairs):
            u, v, p0, p1 = boundary_arc(partition, i, j)
            if p1 - p0 >= 2 * np.pi - 1e-9:
                phis = np.linspace(p0, p1, n_arc_samples, endpoint=False)
            else:
                phis = np.linspace(p0, p1, n_arc_samples + 2)[1:-1]
            dirs = np.cos(phis)[:, None] * u + np.sin(phis)[:, None] * v
            ivals = ray_intervals(probe, self.center, dirs)
            rho = np.array([iv[0, 1] if len(iv) else 0.0 for iv in ivals])
            frames.append(
                PairFrame(idx, i, j, partition.pair_normal(i, j), u, v, p0, p1, phis, float(np.median(rho)), ivals)
            )
        self.frames = frames
        # padded slab constraints: [pair, side] -> inward unit normals m_qk of the non-owner q's other planes
        kmax = max(1, max((len(partition.neighbours(q)) - 1 for q in range(self.n_parts)), default=1))
        P = len(frames)
        self.slab_m = np.zeros((P, 2, kmax, 3))
        self.slab_mask = np.zeros((P, 2, kmax), dtype=bool)
        for f in frames:
            for side, (o, q) in enumerate(((f.i, f.j), (f.j, f.i))):
                ks = [k for k in partition.neighbours(q) if k != o]
                for c, k in enumerate(ks):
                    m = d[q] - d[k]
                    self.slab_m[f.index, side, c] = m / np.linalg.norm(m)
                    self.slab_mask[f.index, side, c] = True
        self.pair_tau = np.full(P, float(tau))  # per-pair margin (relaxed pair by pair when nothing fits)
        # smallest half extent of a verified candidate's teeth (mm; cnc3: half of 4R - C, core.kinematic_design.tool_sizes)
        self.min_half = 0.0
        # the tool's own bound (mm; cnc3: half of 2R + C): pairs with no tooth that wide get proposals no
        # narrower (search.build_pools's fallback)
        self.tool_half = 0.0
        self.built = (0.0, 0.0)  # (r0, C) mm: the realization's tooth corner radius and clearance
        self.normals = np.array([f.normal for f in frames]).reshape(-1, 3)
        # padded sampling tables: [pair, angle] weights and [pair, angle, stretch] inside-intervals
        n_phi = n_arc_samples
        w_ang = np.sin(np.pi * (np.arange(n_phi) + 1) / (n_phi + 1))  # middle angles: widest face
        self.ang_cdf = np.cumsum(w_ang) / w_ang.sum()
        self.phis = np.array([f.phis for f in frames]).reshape(P, n_phi)
        self.spacing = np.array([(f.phi1 - f.phi0) / (n_phi + 1) for f in frames])
        m_iv = max(1, max((len(iv) for f in frames for iv in f.intervals), default=1))
        self.iv = np.zeros((P, n_phi, m_iv, 2))
        iv_w = np.zeros((P, n_phi, m_iv))
        for f in frames:
            for k, iv in enumerate(f.intervals):
                if len(iv):
                    self.iv[f.index, k, : len(iv)] = iv
                    iv_w[f.index, k, : len(iv)] = (iv[:, 1] - iv[:, 0]) * (iv[:, 1] + iv[:, 0])
        tot = iv_w.sum(axis=2, keepdims=True)
        self.iv_cdf = np.where(tot > 0, np.cumsum(iv_w, axis=2) / np.where(tot > 0, tot, 1.0), 1.0)
        self.owner = np.array([[f.i, f.j] for f in frames], dtype=int).reshape(-1, 2)
        self._sd_grid: SignedDistanceGrid | None = None  # sd_grid(), sampled on first use
        self.pools: list[TeethBatch | None] | None = None  # the fast search's tooth pools (search.build_pools)

    @property
    def tau(self) -> float:
        """The nominal margin (mm); setting it resets every pair's margin."""
        return self.tau_nominal

    @tau.setter
    def tau(self, value: float) -> None:
        self.tau_nominal = float(value)
        self.pair_tau[:] = float(value)

    @property
    def n_pairs(self) -> int:
        return len(self.frames)

    def owner_of(self, pair: np.ndarray, side: np.ndarray) -> np.ndarray:
        return self.owner[pair, side]

    def non_owner_of(self, pair: np.ndarray, side: np.ndarray) -> np.ndarray:
        return self.owner[pair, 1 - side]

    # ----------------------------------------------------------------- teeth
    def tooth_axes(self, pair, phi, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per tooth (all (S, 3)): the pair plane's normal n, the ray r at angle phi in the plane, and
        the base rectangle's axes au (at angle theta from r) and av = n x au."""
        n = self.normals[pair]
        u = np.array([self.frames[p].u for p in pair]).reshape(-1, 3)
        v = np.array([self.frames[p].v for p in pair]).reshape(-1, 3)
        r = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
        t = np.cross(n, r)
        au = np.cos(theta)[:, None] * r + np.sin(theta)[:, None] * t
        return n, r, au, np.cross(n, au)

    def make_teeth(
        self,
        pair,
        side,
        phi,
        rho,
        theta,
        half_u,
        half_v,
        depth,
        min_half: np.ndarray | None = None,
        min_depth: np.ndarray | None = None,
    ) -> TeethBatch:
        """Build and fit teeth from search parameters (see module docstring); nothing is grown.
        min_half, min_depth (mm, per tooth): the smallest half extent and depth fit may keep (default
        0.6 x and 1 x the pair's margin)."""
        pair = np.asarray(pair, dtype=int)
        side = np.asarray(side, dtype=int)
        n, r, au, av = self.tooth_axes(pair, phi, theta)
        center = self.center + np.asarray(rho)[:, None] * r
        sweep = np.where(side[:, None] == 0, -n, n)
        return self.fit(
            TeethBatch(
                pair,
                side,
                center,
                au,
                av,
                sweep,
                np.asarray(half_u, float).copy(),
                np.asarray(half_v, float).copy(),
                np.asarray(depth, float).copy(),
                np.ones(len(pair), dtype=bool),
                np.zeros(len(pair)),
            ),
            min_half=min_half,
            min_depth=min_depth,
        )

    def fit(self, b: TeethBatch, min_half: np.ndarray | None = None, min_depth: np.ndarray | None = None) -> TeethBatch:
        """Shrink the base rectangle and clip the depth so the tooth lies in its half slab with margin tau.

        min_half, min_depth (mm, per tooth; default 0.6 tau and tau) are the smallest half extent and
        depth kept.  Given, min_depth marks tight proposals: their depth may keep min_depth of the
        centre's room (not only half of it)."""
        tau = self.pair_tau[b.pair]  # (S,)
        tight = min_depth is not None
        min_half = 0.6 * tau if min_half is None else min_half
        min_depth = tau if min_depth is None else min_depth
        tk = tau[:, None]
        m = self.slab_m[b.pair, b.side]  # (S, k, 3)
        mask = self.slab_mask[b.pair, b.side]  # (S, k)
        gc = np.einsum("skd,sd->sk", m, b.center - self.center)
        wm = np.einsum("skd,sd->sk", m, b.sweep)  # (S, k)
        slope = np.maximum(1.0 - wm, 1e-12)  # depth cost per plane: s (1 - w.m)
        # reserve depth first: at most half of the room the centre has, so the base keeps some width
        d_centre = np.where(mask, (gc - tk) / slope, np.inf).min(axis=1)
        keep = np.maximum(0.5 * d_centre, min_depth) if tight else 0.5 * d_centre
        b.depth = np.clip(np.minimum(b.depth, keep), 0.0, None)
        cu = np.abs(np.einsum("skd,sd->sk", m, b.axis_u))
        cv = np.abs(np.einsum("skd,sd->sk", m, b.axis_v))
        reach = cu * b.half_u[:, None] + cv * b.half_v[:, None]
        room = gc - tk - b.depth[:, None] * slope
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(mask & (reach > 0), room / reach, np.inf)
            lam = np.maximum(np.clip(lam.min(axis=1), -np.inf, 1.0), 0.0)
            hu, hv = b.half_u * lam, b.half_v * lam
            # too thin after uniform shrinking: keep the short side at min_half, fit the long one
            thin = np.minimum(hu, hv) < min_half
            if thin.any():
                mh = np.broadcast_to(min_half, hu.shape)[:, None]
                hv_given = np.where(mask & (cv > 0), (room - cu * mh) / cv, np.inf).min(axis=1)
                hu_given = np.where(mask & (cu > 0), (room - cv * mh) / cu, np.inf).min(axis=1)
                a_hv = np.minimum(hv_given, b.half_v)  # option A: hu = min_half
                a_hu = np.minimum(hu_given, b.half_u)  # option B: hv = min_half
                mh1 = mh[:, 0]
                use_a = a_hv >= a_hu
                new_hu = np.where(use_a, mh1, a_hu)
                new_hv = np.where(use_a, a_hv, mh1)
                hu = np.where(thin, new_hu, hu)
                hv = np.where(thin, new_hv, hv)
        b.half_u, b.half_v = hu, hv
        short = np.minimum(b.half_u, b.half_v)
        viol = np.maximum(min_half - short, 0.0)
        centre_gap = np.where(mask, tk - gc, -np.inf).max(axis=1)
        viol += np.maximum(centre_gap, 0.0)
        # depth: s <= (g_k(b) - tau) / (1 - w.m_k) over the 4 base corners
        corners = self.base_corners(b)  # (S, 4, 3)
        g = np.einsum("skd,scd->sck", m, corners - self.center)  # (S, 4, k)
        smax = np.where(mask[:, None, :], (g - tk[:, :, None]) / slope[:, None, :], np.inf).min(axis=(1, 2))
        b.depth = np.minimum(b.depth, smax)
        viol += np.maximum(min_depth - b.depth, 0.0)
        b.violation = viol
        b.ok = viol <= 0
        return b

    @staticmethod
    def base_corners(b: TeethBatch) -> np.ndarray:
        return (
            b.center[:, None, :]
            + _SIGNS[None, :, 0:1] * (b.half_u[:, None] * b.axis_u)[:, None, :] * 1.0
            + _SIGNS[None, :, 1:2] * (b.half_v[:, None] * b.axis_v)[:, None, :]
        )

    def vertices(self, b: TeethBatch) -> np.ndarray:
        base = self.base_corners(b)
        return np.concatenate([base, base + (b.depth[:, None] * b.sweep)[:, None, :]], axis=1)

    @staticmethod
    def wall_proxies(b: TeethBatch) -> tuple[np.ndarray, np.ndarray]:
        """(S, 16, 3) proxy corners on the 4 side walls and (S, 16, 3) their inward normals.

        Order: wall (+u, -u, +v, -v), then along the wall (-, +), then along the sweep (near, far)."""
        au, av, hu, hv = b.axis_u, b.axis_v, b.half_u, b.half_v
        eu, ev = PROXY_INSET * hu, PROXY_INSET * hv
        s_lo, s_hi = PROXY_INSET * b.depth, (1 - PROXY_INSET) * b.depth
        axis = np.stack([au, au, av, av], axis=1)  # (S, 4, 3) across each wall
        offset = np.stack([hu, -hu, hv, -hv], axis=1)  # (S, 4) the wall's position on it
        other = np.stack([av, av, au, au], axis=1)
        reach = np.stack([hv - ev, hv - ev, hu - eu, hu - eu], axis=1)
        along = np.stack([-reach, -reach, reach, reach], axis=2)  # (S, 4, 4) per corner
        sweep = np.stack([s_lo, s_hi, s_lo, s_hi], axis=1)  # (S, 4)
        pts = (
            b.center[:, None, None, :]
            + (offset[:, :, None] * axis)[:, :, None, :]
            + along[..., None] * other[:, :, None, :]
            + (sweep[:, None, :, None] * b.sweep[:, None, None, :])
        )
        return pts.reshape(len(b), 16, 3), np.repeat(np.stack([-au, au, -av, av], axis=1), 4, axis=1)

    def check_shape(self, b: TeethBatch) -> TeethBatch:
        """Vertices >= tau inside the shape, proxy corners >= tau / 2 inside; sets ok and adds violation.

        The exact probe is the search's most expensive step and costs mostly per call: it gets one call
        for the vertices and proxies together, and none for points the sampled grid proves inside (they
        add max(sd + margin, 0) = 0 to the violation either way)."""
        S = len(b)
        if S == 0:
            return b
        tau = self.pair_tau[b.pair]
        cap = 2.0 * float(tau.max())
        verts = self.vertices(b).reshape(-1, 3)
        v_margin = np.repeat(tau, 8)
        v_in, v_unsure = self.sd_grid().decision(verts, v_margin)
        pts, margin, skip = [verts], [v_margin], [v_in]
        # in a convex shape the signed distance is convex, so proxy corners (inside the prism, the hull
        # of the vertices) are at least tau inside too; else the proxies of every tooth that may pass
        proxies = not (self.probe.convex and self.probe.convexity_defect <= 0.25 * float(tau.min()))
        if proxies:
            maybe = np.nonzero(~(~v_in & ~v_unsure).reshape(S, 8).any(axis=1))[0]  # no vertex proven out
            prox = self.wall_proxies(b.take(maybe))[0].reshape(-1, 3)
            p_margin = np.repeat(0.5 * tau[maybe], 16)
            pts.append(prox)
            margin.append(p_margin)
            skip.append(self.sd_grid().decision(prox, p_margin)[0])
        pts, skip = np.concatenate(pts), np.concatenate(skip)
        sd = np.full(len(pts), -cap)
        todo = np.nonzero(~skip)[0]
        if len(todo):
            sd[todo] = self.probe.signed_distance(pts[todo], cap=cap)
        viol = np.maximum(sd[: 8 * S].reshape(S, 8) + tau[:, None], 0.0).max(axis=1)
        if proxies:
            sd_p = np.full((S, 16), cap)  # teeth with a vertex proven outside fail anyway
            sd_p[maybe] = sd[8 * S :].reshape(len(maybe), 16)
            inner = np.nonzero(viol <= 0)[0]
            viol[inner] += np.maximum(sd_p[inner] + 0.5 * tau[inner, None], 0.0).max(axis=1)
        b.violation = b.violation + viol
        b.ok = b.ok & (viol <= 0)
        return b

    # ----------------------------------------------------------------- rows and contacts
    def pair_rows(self, b: TeethBatch) -> np.ndarray:
        """(S, 16, 6) relative-twist rows (m, rho x m) of each tooth's wall proxies, rho = (r - C) / L."""
        pts, nrm = self.wall_proxies(b)
        rho = (pts - self.center) / self.length
        return np.concatenate([nrm, np.cross(rho, nrm)], axis=2)

    def pair_ratio(self, b: TeethBatch) -> np.ndarray:
        """sigma_5 / sigma_1 of each tooth's own rows: > 0 means the tooth alone locks its pair to one slide."""
        rows = self.pair_rows(b)
        s = np.linalg.svd(rows, compute_uv=False)
        return s[:, 4] / np.maximum(s[:, 0], 1e-300)

    def sliding_contacts(self, b: TeethBatch, in_shape: bool | str = False) -> PointContacts:
        """Wall-proxy contacts; in_shape=True takes the in-shape proxies (needed once teeth are ridges),
        judged by the exact probe, in_shape="fast" by the sampled grid (for ranking only)."""
        if in_shape:
            pts, nrm, ok = self.wall_proxies_in_shape(b, fast=(in_shape == "fast"))
        else:
            pts, nrm = self.wall_proxies(b)
            ok = np.ones(pts.shape[:2], dtype=bool)
        owner = np.repeat(self.owner_of(b.pair, b.side), 16)
        other = np.repeat(self.non_owner_of(b.pair, b.side), 16)
        region = np.repeat(np.arange(len(b)) * 4, 16) + np.tile(np.repeat(np.arange(4), 4), len(b))
        keep = ok.reshape(-1).copy()
        if in_shape:  # a wall with few points inside can pick one point for two extremes: one row is enough
            for w in range(4):
                for c in range(1, 4):
                    for d in range(c):
                        a, e = 4 * w + c, 4 * w + d
                        same = ok[:, a] & ok[:, e] & np.all(pts[:, a] == pts[:, e], axis=1)
                        keep.reshape(len(b), 16)[same, a] = False
        return PointContacts(pts.reshape(-1, 3)[keep], nrm.reshape(-1, 3)[keep], owner[keep], other[keep], region[keep])

    # ----------------------------------------------------------------- ridges (teeth beyond the shape)
    def sd_grid(self) -> SignedDistanceGrid:
        """The probe's sampled signed distance (core/kinematic_design/sd_grid.py), built on first use."""
        if self._sd_grid is None:
            self._sd_grid = SignedDistanceGrid.sample(self.probe)
        return self._sd_grid

    @staticmethod
    def wall_grid(b: TeethBatch, grid: int, inset: float = PROXY_INSET) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points on the 4 side walls: (S, 4, grid^2, 3), inward normals (S, 4, 3) and the wall
        coordinates (grid^2, 2) in [-1, 1]^2 (along the other rectangle axis, along the sweep).
        Wall order and normals as in wall_proxies; inset as a fraction of each extent."""
        a = np.linspace(-(1 - inset), 1 - inset, grid)
        s = np.linspace(inset, 1 - inset, grid)
        A, Sg = np.meshgrid(a, s, indexing="ij")
        A, Sg = A.reshape(-1), Sg.reshape(-1)
        au, av, hu, hv = b.axis_u, b.axis_v, b.half_u, b.half_v
        axis = np.stack([au, au, av, av], axis=1)  # (S, 4, 3) across each wall
        offset = np.stack([hu, -hu, hv, -hv], axis=1)  # (S, 4) the wall's position on it
        other = np.stack([av, av, au, au], axis=1)
        ohalf = np.stack([hv, hv, hu, hu], axis=1)
        pts = (
            b.center[:, None, None, :]
            + (offset[:, :, None, None] * axis[:, :, None, :])
            + (A[None, None, :] * ohalf[:, :, None])[..., None] * other[:, :, None, :]
            + (Sg[None, :] * b.depth[:, None])[:, None, :, None] * b.sweep[:, None, None, :]
        )
        nrm = np.stack([-au, au, -av, av], axis=1)
        coords = np.column_stack([A / max(1 - inset, 1e-12), (2 * Sg - 1) / max(1 - 2 * inset, 1e-12)])
        return pts, nrm, coords

    def wall_proxies_in_shape(self, b: TeethBatch, fast: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(S, 16, 3) proxy corners, (S, 16, 3) normals and (S, 16) mask: per wall the 4 points of a
        PROXY_GRID x PROXY_GRID inset grid that are extreme along (+-a +-s) among those >= tau / 2 inside
        the shape (exact probe, or the sampled grid with fast=True).  A tooth wholly inside gets the
        inset corners of wall_proxies; a wall with no point inside gets no proxy (mask False)."""
        S = len(b)
        G = PROXY_GRID
        pts, nrm, co = self.wall_grid(b, G)
        tau = self.pair_tau[b.pair] if len(b) else np.zeros(0)
        flat = pts.reshape(-1, 3)
        marg = np.repeat(0.5 * tau, 4 * G * G)
        if fast:
            inside = (self.sd_grid().fast(flat) <= -marg).reshape(S, 4, G * G)
        else:
            inside = self.sd_grid().inside_with_margin(flat, marg).reshape(S, 4, G * G)
        # per wall and corner direction (+-a +-s, in wall_proxies' order) the extreme inside point
        keys = np.stack([sa * co[:, 0] + ss * co[:, 1] for sa in (-1.0, 1.0) for ss in (-1.0, 1.0)])  # (4, G^2)
        sc = np.where(inside[:, :, None, :], keys[None, None], -np.inf)  # (S, 4, 4, G^2)
        pick = sc.argmax(axis=3)
        chosen = np.take_along_axis(pts[:, :, None], pick[..., None, None], axis=3)[:, :, :, 0, :]  # (S, 4, 4, 3)
        out_ok = np.repeat(inside.any(axis=2), 4, axis=1)
        return chosen.reshape(S, 16, 3), np.repeat(nrm, 4, axis=1), out_ok


def rects_apart(b1: TeethBatch, i, b2: TeethBatch, j, gap: float):
    """Are base rectangles b1[i] and b2[j] (same pair plane) at least gap apart?  (separating axes)

    i and j may be index arrays (broadcast against each other): then one bool per pair of indices,
    so the growth can test a whole pool at once instead of tooth by tooth.  Written as a few
    stacked products: the search and growth call it hundreds of times on single teeth."""
    e1 = np.stack([b1.axis_u[i], b1.axis_v[i]], axis=-2)  # (..., 2, 3) rectangle axes
    e2 = np.stack([b2.axis_u[j], b2.axis_v[j]], axis=-2)
    e1, e2 = np.broadcast_arrays(e1, e2)
    axes = np.concatenate([e1, e2], axis=-2)  # (..., 4, 3) candidate separating axes
    h1 = np.stack([b1.half_u[i], b1.half_v[i]], axis=-1)[..., None, :]
    h2 = np.stack([b2.half_u[j], b2.half_v[j]], axis=-1)[..., None, :]
    r1 = (np.abs(axes @ np.swapaxes(e1, -1, -2)) * h1).sum(axis=-1)  # (..., 4) half widths on each axis
    r2 = (np.abs(axes @ np.swapaxes(e2, -1, -2)) * h2).sum(axis=-1)
    dist = np.abs((axes @ (b1.center[i] - b2.center[j])[..., :, None])[..., 0])
    apart = (dist >= r1 + r2 + gap).any(axis=-1)
    return apart if apart.ndim else bool(apart)


def thin_teeth(ctx: DesignContext, b: TeethBatch, tau: float) -> np.ndarray:
    """(S,) bool: the teeth that make walls thinner than tau (mm) by the realization's own rules
    (core.realize.teeth.thin_reasons and repair_teeth, with their 2 % slack): width 2 min(half) or
    depth < 0.98 tau, a vertex nearer than 0.96 tau to another cone plane of the non-owner than to
    Pi_ij, or a footprint nearer than tau to another tooth of the same pair."""
    if len(b) == 0:
        return np.zeros(0, dtype=bool)
    out = (2 * np.minimum(b.half_u, b.half_v) < 0.98 * tau) | (b.depth < 0.98 * tau)
    m = ctx.slab_m[b.pair, b.side]
    mask = ctx.slab_mask[b.pair, b.side]
    gc = np.einsum("skd,sd->sk", m, b.center - ctx.center)
    slope = np.maximum(1.0 - np.einsum("skd,sd->sk", m, b.sweep), 0.0)
    worst = (
        gc
        - np.abs(np.einsum("skd,sd->sk", m, b.axis_u)) * b.half_u[:, None]
        - np.abs(np.einsum("skd,sd->sk", m, b.axis_v)) * b.half_v[:, None]
        - b.depth[:, None] * slope
    )
    out |= np.any(mask & (worst < 0.96 * tau), axis=1)
    idx = np.arange(len(b))
    for p in np.unique(b.pair):
        sel = idx[b.pair == p]
        if len(sel) > 1:
            apart = rects_apart(b, sel[:, None], b, sel[None, :], tau) | np.eye(len(sel), dtype=bool)
            out[sel] |= ~apart.all(axis=1)
    return out


def batch_from_model(ctx: DesignContext, model: InterfaceModel) -> TeethBatch:
    """The teeth of an InterfaceModel as a TeethBatch (recomputed from the stored geometry), with the
    pair indices of ctx.frames."""
    batch, pairs = _model_batch(model)
    index = {(f.i, f.j): f.index for f in ctx.frames}
    frame_of = np.array([index[p] for p in pairs], dtype=int)
    return replace(batch, pair=frame_of[batch.pair] if len(batch.pair) else batch.pair)


def model_from_batch(ctx: DesignContext, b: TeethBatch) -> InterfaceModel:
    pairs = []
    for f in ctx.frames:
        teeth = [
            Tooth(b.center[s], b.axis_u[s], b.half_u[s], b.half_v[s], b.depth[s], f.i if b.side[s] == 0 else f.j)
            for s in np.nonzero(b.pair == f.index)[0]
        ]
        pairs.append(PairInterface(f.i, f.j, f.normal, teeth))
    return InterfaceModel(ctx.partition.directions, ctx.sphere, pairs)


def model_contacts(ctx: DesignContext, model: InterfaceModel, n_plane: int = 2) -> PointContacts:
    """All point contacts of a design, rebuilt from its teeth: wall proxies (sliding), cap centres inside
    the shape and cone-plane points (separating).  Cone-plane points lie on gamma_ij at 0.5 R from C,
    outside every tooth base, so they are inside the shape and on the plain cone face."""
    b = batch_from_model(ctx, model)
    sets = []
    if len(b):
        sets.append(ctx.sliding_contacts(b, in_shape=True))
        # one point per cap (its centre, when inside the shape): separating rows need no hull
        cp = b.center + b.depth[:, None] * b.sweep
        cn = -b.sweep
        inside = ctx.probe.contains(cp, margin=0.25 * ctx.tau)
        owner = ctx.owner_of(b.pair, b.side)
        other = ctx.non_owner_of(b.pair, b.side)
        if inside.any():
            sets.append(PointContacts(cp[inside], cn[inside], owner[inside], other[inside], np.arange(len(b))[inside]))
    r = 0.5 * ctx.sphere.radius
    for f in ctx.frames:
        full = f.phi1 - f.phi0 >= 2 * np.pi - 1e-9
        phis = (
            np.linspace(f.phi0, f.phi1, n_plane, endpoint=False)
            if full
            else np.linspace(f.phi0, f.phi1, n_plane + 2)[1:-1]
        )
        pts = ctx.center + r * (np.cos(phis)[:, None] * f.u + np.sin(phis)[:, None] * f.v)
        if ctx.centre_in_hole:  # a centre in a hole: the face exists only where its rays cross the material
            pts = _face_points(f, ctx.center, n_plane)
        keep = np.ones(len(pts), dtype=bool)
        for s in np.nonzero(b.pair == f.index)[0]:
            rel = pts - b.center[s]
            keep &= ~(
                (np.abs(rel @ b.axis_u[s]) <= b.half_u[s] + ctx.tau * 0.1)
                & (np.abs(rel @ b.axis_v[s]) <= b.half_v[s] + ctx.tau * 0.1)
            )
        if keep.any():
            k = int(keep.sum())
            sets.append(PointContacts(pts[keep], np.repeat(f.normal[None], k, axis=0), [f.i] * k, [f.j] * k, [0] * k))
    return PointContacts.concatenate(sets)


def _face_points(f: PairFrame, centre: np.ndarray, n: int) -> np.ndarray:
    """Up to n points (mm) of pair f's cone face inside the shape, for a centre in a hole: the middles of
    the first inside stretch of its longest sample rays (none when the face misses the material)."""
    spans = [(float(iv[0, 1] - iv[0, 0]), k) for k, iv in enumerate(f.intervals) if len(iv)]
    pts = []
    for _, k in sorted(spans, reverse=True)[:n]:
        d = np.cos(f.phis[k]) * f.u + np.sin(f.phis[k]) * f.v
        pts.append(centre + 0.5 * float(f.intervals[k][0].sum()) * d)
    return np.array(pts).reshape(-1, 3)


def _model_batch(model: InterfaceModel) -> tuple[TeethBatch, list[tuple[int, int]]]:
    """All teeth of a model as one batch (pair index = position in model.pairs), without a context."""
    pair, side, center, au, hu, hv, depth, normals = [], [], [], [], [], [], [], []
    for idx, p in enumerate(model.pairs):
        for t in p.teeth:
            pair.append(idx)
            side.append(0 if t.owner == p.i else 1)
            center.append(t.center)
            au.append(t.axis_u)
            hu.append(t.half_u)
            hv.append(t.half_v)
            depth.append(t.depth)
            normals.append(p.normal)
    side_a = np.array(side, dtype=int)
    n = np.array(normals).reshape(-1, 3)
    au_a = np.array(au).reshape(-1, 3)
    b = TeethBatch(
        np.array(pair, dtype=int),
        side_a,
        np.array(center).reshape(-1, 3),
        au_a,
        np.cross(n, au_a),
        np.where(side_a[:, None] == 0, -n, n),
        np.array(hu, float),
        np.array(hv, float),
        np.array(depth, float),
        np.ones(len(pair), dtype=bool),
        np.zeros(len(pair)),
    )
    return b, [(p.i, p.j) for p in model.pairs]


WALLS = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]  # vertex indices of the 4 side walls
CAP = [4, 5, 6, 7]
BASE = [0, 1, 2, 3]


def interface_faces(model: InterfaceModel) -> list[dict]:
    """The design record's face list: per tooth its 8 vertices, the 4 sliding walls, the separating
    cap, the base (where it grows out of its owner, on Pi_ij) and its 16 wall-proxy contacts.
    Parts are 1-based here, as in every user-facing record."""
    b, pairs = _model_batch(model)
    if len(b) == 0:
        return []
    pts, nrm = DesignContext.wall_proxies(b)
    out = []
    for s in range(len(b)):
        i, j = pairs[b.pair[s]]
        p = model.pairs[b.pair[s]]
        t = p.teeth[[k for k in range(len(b)) if b.pair[k] == b.pair[s]].index(s)]
        verts = p.tooth_vertices(t)
        out.append(
            {
                "pair": [i + 1, j + 1],
                "owner": int(t.owner) + 1,
                "into": (j if t.owner == i else i) + 1,
                "vertices": verts.tolist(),
                "sliding_walls": WALLS,
                "separating_cap": CAP,
                "base": BASE,
                "proxies": {
                    "points": pts[s].tolist(),
                    "normals": nrm[s].tolist(),
                    "normal_points": "from the part it pokes into, into the owner",
                },
            }
        )
    return out
