"""The thin-material rule predicted on a mesh split, before any B-rep boolean (docs/design.md section 7).

A candidate whose cuts make thin material (cone faces grazing a thin wall, a tooth wall running
beside the surface, a cone plane through a convex edge) used to cost a full realization -- split,
islands, clearance, rounds -- before the rule on the final parts rejected it.  Here the input's
own tessellation (the one the rule already measures the input on) is cut by the primitive regions
G_i with double-precision manifold3d booleans (milliseconds), islands go to the part they touch
most, and the same rule (core.fabrication.thickness.thin_rule, same sampler, same inherited test)
is measured on the pieces.

It decides only clear cases: the allowance is MAX_EXCESS + MARGIN, where MARGIN covers the
sampling noise between two 2000-sample estimates (<= 1.6 points standard error) and the mesh's
deflection.  The nominal regions are used (no clearance, square tooth corners): a clearance only
thins the walls, so a candidate that fails here fails the final rule too.  The realization then
rejects it at once (unless the thin spots lie beside teeth the final rule would repair, or
allow_thin).  Lengths in mm, shares are fractions of surface area.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import manifold3d as mf
import numpy as np

from core.fabrication.thickness import (
    DEFAULT_SAMPLES,
    MAX_EXCESS,
    ThinReport,
    input_thinness,
    on_input_by_triangle,
    thin_rule,
)
from core.io.mesh_parts import _solids, manifold_of, triangles_of
from core.model.cones import ConePartition
from core.model.interface import InterfaceModel
from core.realize.polyhedra import halfspace_vertices
from core.realize.primitives import box_halfspaces, box_points, cone_halfspaces, iter_teeth, tooth_frame

MARGIN = 0.03  # decide only when the predicted excess passes the allowance by 3 points
SLIVER_REL = 1e-9  # shells below this share of the input's volume are boolean round-off


@dataclass
class ThinPrescreen:
    """The predicted rule (report.max_excess = MAX_EXCESS + MARGIN), islands moved, seconds."""

    report: ThinReport
    islands_moved: list[dict]
    seconds: float

    @property
    def fails(self) -> bool:
        """The final rule will break too (beyond the sampling noise)."""
        return not self.report.ok

    def to_dict(self) -> dict:
        rep = self.report.to_dict()
        return {
            "ran": True,
            "on": "input tessellation cut by the nominal regions (manifold3d)",
            "fails": self.fails,
            "allowance": float(self.report.max_excess),
            "where": rep["where"],
            "parts": [
                {k: p[k] for k in ("part", "share", "inherited", "excess", "min_thickness")} for p in rep["parts"]
            ],
            "islands_moved": self.islands_moved,
            "seconds": self.seconds,
        }


def _tooth_extension(tooth) -> float:
    """How far a tooth's prism reaches back into its owner's cone (mm): as the B-rep hole's base, so
    the owner's cone and its tooth overlap instead of touching along one face (a union of two
    touching meshes can stay two shells)."""
    return 0.25 * min(tooth.half_u, tooth.half_v, tooth.depth)


def regions(
    model: InterfaceModel, partition: ConePartition, lo: np.ndarray, hi: np.ndarray, cones_cache: dict | None = None
) -> list[mf.Manifold]:
    """Nominal G_i = (F_i minus neighbours' teeth) union own teeth, as manifolds in the box lo..hi (mm).
    Every piece is a convex hull of exact vertices (cones from their half-spaces, teeth from their
    corners); tooth corners stay square (cnc3's rounds change the area by far less than MARGIN).
    cones_cache: where the cone manifolds of a partition and box are kept (_source's, per input manifold)."""
    cones = _cones(partition, lo, hi, {} if cones_cache is None else cones_cache)
    if model.steps:
        from core.realize.thin_steps import stepped_cones_manifold

        cones = stepped_cones_manifold(cones, partition, model.steps, lo, hi)
    own: list[list[mf.Manifold]] = [[] for _ in cones]
    holes: list[list[mf.Manifold]] = [[] for _ in cones]
    for ref, pair, tooth in iter_teeth(model):
        prism = mf.Manifold.hull_points(
            box_points(tooth_frame(pair, tooth), tooth.half_u, tooth.half_v, -_tooth_extension(tooth), tooth.depth)
        )
        own[ref.owner].append(prism)
        holes[ref.other].append(prism)
    out = []
    for g, h, o in zip(cones, holes, own):
        if h:
            g = g - mf.Manifold.batch_boolean(h, mf.OpType.Add)
        if o:
            g = mf.Manifold.batch_boolean([g] + o, mf.OpType.Add)
        out.append(g)
    return out


def _cones(partition: ConePartition, lo: np.ndarray, hi: np.ndarray, cache: dict) -> list[mf.Manifold]:
    """The cones F_i cut to the box lo..hi (mm) as manifolds, kept in `cache` by directions, centre and box:
    the thin-aware centre search's bare-cone check and every candidate's pre-screen of a design cut the
    same input tessellation around the same centre (manifolds are immutable, so sharing them is safe)."""
    key = (
        partition.directions.tobytes(),
        tuple(partition.pairs),
        partition.center.tobytes(),
        lo.tobytes(),
        hi.tobytes(),
    )
    if key not in cache:
        if len(cache) >= 8:
            cache.pop(next(iter(cache)))
        box_a, box_b = box_halfspaces(lo, hi)
        cones = []
        for i in range(len(partition.directions)):
            a, b = cone_halfspaces(partition, i, 0.0)
            pts, _, _ = halfspace_vertices(np.vstack([a, box_a]), np.concatenate([b, box_b]))
            cones.append(mf.Manifold.hull_points(pts))
        cache[key] = cones
    return cache[key]


def _source(iv: np.ndarray, it: np.ndarray) -> tuple[mf.Manifold, dict]:
    """The input's tessellation (input_thinness's cached arrays) as one original manifold, built once per
    tessellation for the same reason as _cones, and the cache of cone manifolds cut from it.  The cones
    live and die with their source: a split's triangle order follows the operands' creation order (seen:
    joint_l's pre-screen share 2.15 % with cones made after the source, 1.3 % before), and the rule's
    samples follow that order.  The arrays are kept so their id is not reused."""
    hit = _SOURCES.get(id(iv))
    if hit is None or hit[0] is not iv or hit[1] is not it:
        if len(_SOURCES) >= 4:
            _SOURCES.pop(next(iter(_SOURCES)))
        hit = _SOURCES[id(iv)] = (iv, it, manifold_of(iv, it).as_original(), {})
    return hit[2], hit[3]


_SOURCES: dict[int, tuple[np.ndarray, np.ndarray, mf.Manifold, dict]] = {}


def region_of(model: InterfaceModel, partition: ConePartition, points: np.ndarray) -> np.ndarray:
    """The part whose nominal region holds each point: a tooth's owner inside its prism, else the cone's."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    out = partition.cell_of(pts)
    if model.steps:
        from core.realize.thin_steps import owner_with_steps

        out = owner_with_steps(model.steps, out, pts)
    for ref, pair, tooth in iter_teeth(model):
        f = tooth_frame(pair, tooth)
        d = pts - f.p0
        s = d @ f.w
        inside = (
            (np.abs(d @ f.u) <= tooth.half_u)
            & (np.abs(d @ f.v) <= tooth.half_v)
            & (s >= -_tooth_extension(tooth))
            & (s <= tooth.depth)
        )
        out[inside] = ref.owner
    return out


def _cut_mask(mesh: mf.Manifold, source_id: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles, and True for the triangles that do not come from the input's surface."""
    m = mesh.to_mesh64()
    v, t = triangles_of(mesh)
    starts = np.asarray(m.run_index, dtype=np.int64)
    ids = np.asarray(m.run_original_id, dtype=np.int64)
    cut = np.ones(len(t), dtype=bool)
    for k, oid in enumerate(ids):
        if oid == source_id:
            cut[starts[k] // 3 : starts[k + 1] // 3] = False
    return v, t, cut


def _contact_parts(
    comp: mf.Manifold, source_id: int, model: InterfaceModel, partition: ConePartition, step: float
) -> np.ndarray:
    """Area (mm^2) of a component's cut triangles facing each part's region (just beyond the face)."""
    v, t, cut = _cut_mask(comp, source_id)
    tri = v[t[cut]]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    keep = area > 0
    n = cross[keep] / (2 * area[keep])[:, None]
    beyond = region_of(model, partition, tri[keep].mean(axis=1) + step * n)
    return np.bincount(beyond, weights=area[keep], minlength=model.n_parts)


def thin_prescreen(
    shape, model: InterfaceModel, partition: ConePartition, tau: float, *, samples: int = DEFAULT_SAMPLES, seed: int = 0
) -> ThinPrescreen:
    """The thin-material rule predicted for `model` on `shape` (a build123d Solid), see the module doc.

    Raises RuntimeError when manifold3d cannot take the input's tessellation (the caller then
    relies on the final rule alone)."""
    t0 = time.perf_counter()
    _, (iv, it, idefl) = input_thinness(shape, tau, samples=samples, seed=seed)
    source, cones_cache = _source(iv, it)
    sid = source.original_id()
    lo, hi = iv.min(axis=0), iv.max(axis=0)
    diag = float(np.linalg.norm(hi - lo))
    pad = 0.1 * diag
    rest, pieces = source, []
    for g in regions(model, partition, lo - pad, hi + pad, cones_cache)[:-1]:
        inside, rest = rest.split(g)
        pieces.append(inside)
    pieces.append(rest)  # the regions tile space: the last part keeps what is left
    groups: list[list[mf.Manifold]] = [[] for _ in pieces]
    moved = []
    for i, piece in enumerate(pieces):
        comps, _ = _solids(piece, SLIVER_REL * source.volume())  # largest first, cavities kept inside
        if not comps:
            continue
        groups[i].append(comps[0])
        for c in comps[1:]:
            area = _contact_parts(c, sid, model, partition, 1e-4 * diag)
            area[i] = 0.0
            q = int(np.argmax(area)) if area.max() > 0 else i
            groups[q].append(c)
            if q != i:
                moved.append(
                    {"from_part": i + 1, "to_part": q + 1, "volume": float(c.volume()), "contact_area": float(area[q])}
                )
    surfaces = []
    for g in groups:
        if not g:
            raise RuntimeError("a part gets no material from the mesh split")
        v, t, cut = _cut_mask(g[0] if len(g) == 1 else mf.Manifold.batch_boolean(g, mf.OpType.Add), sid)
        surfaces.append((v, t, on_input_by_triangle(cut)))
    report = thin_rule(
        surfaces, shape, tau, samples=samples, seed=seed, deflection=idefl, max_excess=MAX_EXCESS + MARGIN
    )
    return ThinPrescreen(report, moved, time.perf_counter() - t0)


def screen_candidate(
    shape,
    model: InterfaceModel,
    partition: ConePartition,
    tau: float,
    *,
    allow_thin: bool,
    thin_repairs: int,
    tooth_near,
) -> tuple[dict, InterfaceModel, str | None, int]:
    """The realization's pre-screen: (record for checks["thin_prescreen"], the model to build,
    rejection reason or None, repair rounds used).

    A clear failure is repaired as the final rule would repair it (core.realize.thin_repair: the
    teeth beside the thin spots pulled back or dropped, at most thin_repairs rounds), on the mesh
    split instead of the B-rep; the candidate is rejected when that ends in a clear failure.
    tooth_near(model) -> (point -> (pair, tooth) or None).  Never rejects with allow_thin."""
    from core.realize.thin_repair import repair_thin

    if allow_thin:
        return {"ran": False, "why": "allow_thin: the final rule only reports"}, model, None, 0
    record: dict = {"ran": True, "repairs": []}
    for used in range(thin_repairs + 1):
        try:
            pre = thin_prescreen(shape, model, partition, tau)
        except RuntimeError as exc:  # the final rule still judges the B-rep parts
            record.update(ran=bool(record["repairs"]), why=f"the mesh split failed: {exc}")
            return record, model, None, used
        record.update(pre.to_dict(), repairs=record["repairs"])
        if not pre.fails:
            return record, model, None, used
        fix = repair_thin(model, pre.report, tooth_near(model)) if used < thin_repairs else None
        if fix is None:
            break
        record["repairs"].append({"round_excess": pre.report.worst.excess, "changes": fix[1]})
        model = fix[0]
    return (
        record,
        model,
        (
            f"thin material (predicted on a mesh split, before the B-rep): "
            f"{pre.report.describe(limit=1)}; "
            + (
                "the teeth beside it could not be repaired"
                if record["repairs"]
                else "too little of it lies beside teeth to repair (cone faces made it)"
            )
        ),
        used,
    )


def bare_cones(shape, base: ConePartition, centre, tau: float) -> ThinPrescreen:
    """The prediction for the cone faces alone (no teeth) of `base`'s directions and contact graph
    around `centre` (mm): teeth cannot repair thin material the cone faces make (a cone plane through
    a convex edge of the input leaves two acute wedges along it; one grazing a curved wall, a strip)."""
    from core.model.interface import PairInterface, ReferenceSphere

    part = ConePartition(base.directions, np.asarray(centre, dtype=float), list(base.pairs))
    bare = InterfaceModel(
        part.directions,
        ReferenceSphere(part.center, 1.0),
        [PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    )
    return thin_prescreen(shape, bare, part, tau)


def bare_cones_fail(shape, directions, centre, tau: float) -> bool:
    """Do the cone faces alone around `centre` (mm) clearly break the thin rule on `shape`?"""
    from core.model.cones import cone_partition

    return bare_cones(shape, cone_partition(directions, centre), centre, tau).fails


def sliver_free_centre(shape, directions, centres, tau: float) -> tuple[np.ndarray, list[dict]]:
    """The first of `centres` (mm, preferred first) whose bare cone faces do not clearly break the thin
    rule, and the log of the ones tried; the first centre when none passes (the realization then
    reports the thin material)."""
    tried = []
    for c in centres:
        fails = bare_cones_fail(shape, directions, c, tau)
        tried.append({"centre": [float(x) for x in c], "bare_cones_thin": fails})
        if not fails:
            return np.asarray(c, dtype=float), tried
    return np.asarray(centres[0], dtype=float), tried
