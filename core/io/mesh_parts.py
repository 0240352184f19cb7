"""Mesh outputs at full resolution: cut the user's own mesh by the part regions the B-rep design used.

A mesh input's B-rep parts come from a simplified surface (core.io.mesh_simplify).  Their STL/3MF copies
must instead tile the user's mesh, so the full mesh is cut with double-precision manifold3d booleans by
the same primitive regions G_i (core.realize.primitives: cones and teeth, convex polytopes, so each is the
convex hull of its B-rep vertices, exactly):

* no clearance: the regions tile space, so the mesh is split region by region (Manifold.split), the
  last part keeping what is left: the pieces are complementary by construction;
* clearance c: each part is the mesh intersected with its clearance region G_i^c (gaps between them).

Then the islands: a piece of region i that is not its largest component goes to the part whose B-rep
(nominal parts, tessellated) overlaps it most, as the realization merged it (nearest part when it
overlaps none: a sliver the simplified surface did not have).  Every part must then be one solid; when
one is not, the design is refused (SeveralShells) rather than a file written that `verify` refuses.
Lengths mm, volumes mm^3.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import manifold3d as mf
import numpy as np

SLIVER_REL = 1e-9  # components below this share of the mesh volume are boolean round-off, not material
SEAT_REL = 1e-7  # a tooth's base goes this share of the box diagonal into its owner's cone (_own_teeth)


@dataclass
class MeshParts:
    """Per part: vertices (n, 3) mm and outward triangles (m, 3); the checks measured on them."""

    vertices: list[np.ndarray]
    faces: list[np.ndarray]
    source_volume: float  # the full mesh's volume, mm^3
    volumes: list[float]  # per part, mm^3 (signed volume of its triangles)
    shells: list[int]  # shells per part: 1, plus one per cavity
    volume_rel_error: float  # (sum of parts - source) / source; ~0 without clearance
    islands_moved: list[dict[str, Any]] = field(default_factory=list)
    flat_shells_dropped: int = 0  # zero-volume shells the booleans left along coplanar facets
    timings: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "resolution": "full",
            "source_volume": self.source_volume,
            "volumes": self.volumes,
            "faces": [len(f) for f in self.faces],
            "shells": self.shells,
            "volume_rel_error": self.volume_rel_error,
            "islands_moved": self.islands_moved,
            "flat_shells_dropped": self.flat_shells_dropped,
            "timings": self.timings,
        }


def manifold_of(vertices: np.ndarray, faces: np.ndarray) -> mf.Manifold:
    """A double-precision manifold3d solid; RuntimeError when the triangles are not a closed manifold."""
    m = mf.Manifold(
        mf.Mesh64(
            vert_properties=np.ascontiguousarray(vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(faces, dtype=np.uint64),
        )
    )
    if m.status() != mf.Error.NoError:
        raise RuntimeError(f"the mesh is not a closed manifold for manifold3d ({m.status()})")
    return m


def triangles_of(m: mf.Manifold) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) float64, faces (m, 3) int64) of a manifold3d solid."""
    mesh = m.to_mesh64()
    return (
        np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3].copy(),
        np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3),
    )


def _hull(solid) -> mf.Manifold:
    """A convex B-rep primitive as a manifold: the hull of its vertices (exact for a convex polytope)."""
    pts = np.array([tuple(v) for v in solid.vertices()], dtype=np.float64)
    return mf.Manifold.hull_points(pts)


def _own_teeth(model, clearance: float, seat: float) -> list[list[mf.Manifold]]:
    """Per part its teeth (core.realize.primitives.build_primitives' `own` boxes), each with its base pushed
    `seat` mm back into the owner's side.

    A tooth's base lies on its pair's plane, on the owner's cone face, but only to round-off (gaps of 1e-15 mm
    measured on the blob): manifold3d then keeps the tooth a separate shell of G_i, and the full mesh's part
    comes out in several shells where OCCT's fuse joined them.  The seat overlaps the cone, so the union is
    one solid; it adds at most `seat` times the footprint, in the owner's own cone."""
    from core.realize.primitives import box_points, iter_teeth, tooth_frame

    h = clearance / 2
    own: list[list[mf.Manifold]] = [[] for _ in range(model.n_parts)]
    for ref, pair, tooth in iter_teeth(model):
        # with separating steps the base reaches as far as the hole's (core.realize.primitives.build_primitives)
        base = -0.25 * min(tooth.half_u, tooth.half_v, tooth.depth) - seat if model.steps else -h - seat
        pts = box_points(tooth_frame(pair, tooth), tooth.half_u - h, tooth.half_v - h, base, tooth.depth - h)
        own[ref.owner].append(mf.Manifold.hull_points(pts))
    return own


def region_manifolds(model, lo: np.ndarray, hi: np.ndarray, clearance: float) -> list[mf.Manifold]:
    """G_i (core.realize.primitives.region) as manifolds, in a box lo..hi (mm) that holds the mesh."""
    from core.model.cones import cone_partition
    from core.realize.primitives import build_primitives

    partition = cone_partition(model.directions, model.sphere.center)
    prims = build_primitives(model, partition, lo, hi, clearance)
    own = _own_teeth(model, clearance, SEAT_REL * float(np.linalg.norm(hi - lo)))
    cones = [_hull(c) for c in prims.convex]
    if model.steps:
        from core.realize.thin_steps import stepped_cones_manifold

        cones = stepped_cones_manifold(cones, partition, model.steps, lo, hi, clearance)
    out = []
    for i in range(model.n_parts):
        g = cones[i]
        if prims.holes[i]:
            g = g - mf.Manifold.batch_boolean([_hull(s) for s in prims.holes[i]], mf.OpType.Add)
        if own[i]:
            g = mf.Manifold.batch_boolean([g] + own[i], mf.OpType.Add)
        out.append(g)
    return out


class SeveralShells(Exception):
    """A part of the full-resolution cut stays in several solids: its mesh file would not be one closed
    manifold (`verify` refuses such a file), so the design is refused before anything is written."""


def _owner(piece: mf.Manifold, nominal_parts: list, brep: list) -> tuple[int, float]:
    """The B-rep part that overlaps a piece most (index, overlap mm^3); nearest part if none does.

    brep: a cache, filled with the nominal parts' PartMesh on first use (tessellating them costs seconds,
    and most cuts have no island at all)."""
    if not brep:
        from core.geometry.tessellation import part_meshes

        brep.extend(part_meshes(list(nominal_parts)))
    overlap = [(piece ^ b.manifold).volume() for b in brep]
    q = int(np.argmax(overlap))
    if overlap[q] > 0:
        return q, float(overlap[q])
    from scipy.spatial import cKDTree

    pts, _ = triangles_of(piece)
    dist = [float(cKDTree(b.vertices).query(pts, k=1)[0].min()) for b in brep]
    return int(np.argmin(dist)), 0.0


def _turned(shell: mf.Manifold) -> mf.Manifold:
    """An inside-out shell (a cavity) as the solid it encloses (compose() would not keep the cavity)."""
    v, f = triangles_of(shell)
    return manifold_of(v, f[:, ::-1])


def _solids(piece: mf.Manifold, sliver: float) -> tuple[list[mf.Manifold], int]:
    """The solids of a boolean result, largest first, and how many flat shells were dropped.

    decompose() separates every shell, so a cavity comes out as its own inside-out (negative volume)
    shell: it is put back into the smallest solid whose bounding box holds it.  Shells with |volume|
    below `sliver` (mm^3) are the flat leftovers of cuts along the mesh's own facets."""
    every = piece.decompose()
    outer = [c for c in every if c.volume() > sliver]
    inner = [c for c in every if c.volume() < -sliver]
    dropped = len(every) - len(outer) - len(inner)
    holes: list[list[mf.Manifold]] = [[] for _ in outer]
    for c in inner:
        lo, hi = np.array(c.bounding_box()[:3]), np.array(c.bounding_box()[3:])
        hosts = [
            k
            for k, o in enumerate(outer)
            if np.all(np.array(o.bounding_box()[:3]) <= lo) and np.all(hi <= np.array(o.bounding_box()[3:]))
        ]
        if not hosts:
            raise RuntimeError("a cavity of a cut piece lies in none of its solids")
        holes[min(hosts, key=lambda k: outer[k].volume())].append(c)
    solids = [
        o if not h else o - mf.Manifold.batch_boolean([_turned(c) for c in h], mf.OpType.Add)
        for o, h in zip(outer, holes)
    ]
    return sorted(solids, key=lambda c: -c.volume()), dropped


def _box_of(nominal_parts: list) -> tuple[np.ndarray, np.ndarray]:
    """The nominal parts' joint bounding box (mm), from OCCT (no tessellation)."""
    boxes = [p.bounding_box() for p in nominal_parts]
    return (
        np.min([tuple(bb.min) for bb in boxes], axis=0),
        np.max([tuple(bb.max) for bb in boxes], axis=0),
    )


def _one_solid(group: list[mf.Manifold], part: int, sliver: float) -> tuple[mf.Manifold, int]:
    """A part's pieces united into one solid, and how many flat shells the union left (dropped).

    Pieces cut by the same splits touch along shared cut faces; manifold3d's union joins them but can
    leave zero-volume films there, which would be extra shells of the file.  SeveralShells when the
    material itself stays in more than one solid."""
    m = group[0] if len(group) == 1 else mf.Manifold.batch_boolean(group, mf.OpType.Add)
    solids, dropped = _solids(m, sliver)
    if len(solids) != 1:
        vols = ", ".join(f"{c.volume():.4g}" for c in solids)
        raise SeveralShells(
            f"the full-resolution mesh of part {part + 1} comes out as {len(solids)} separate solids "
            f"(volumes {vols} mm^3) where its B-rep part is one; no file was written: try another --seed "
            "or a larger --mesh-faces"
        )
    pinched = _pinched_edges(*triangles_of(solids[0]))
    if pinched:
        raise SeveralShells(
            f"the full-resolution mesh of part {part + 1} touches itself along {pinched} edges (its pieces meet "
            "there by an edge, not a face), so its STL would not be a closed manifold; no file was written: "
            "try another --seed or a larger --mesh-faces"
        )
    return solids[0], dropped


def _pinched_edges(v: np.ndarray, f: np.ndarray) -> int:
    """Edges not shared by exactly two triangles once vertices at the same position are one, as every STL
    reader sees the file, in single precision (manifold3d keeps touching solids' coincident vertices apart)."""
    from core.io.mesh import edge_counts

    _, weld = np.unique(v.astype(np.float32), axis=0, return_inverse=True)  # as the file stores them
    _, _, counts = edge_counts(weld.reshape(-1)[f])
    return int(np.sum(counts != 2))


def cut_full_mesh(
    vertices: np.ndarray, faces: np.ndarray, model, nominal_parts: list, clearance: float = 0.0
) -> MeshParts:
    """The full mesh (closed, outward, mm) cut into the parts of a realized design, one solid each.

    model: the realization's InterfaceModel (Realization.model: the teeth built, after repairs);
    nominal_parts: the realization's nominal B-rep parts (to send islands where the B-rep sent them);
    clearance: mm, as given to realize.  Raises SeveralShells when a part cannot be made one solid.
    """
    import time

    from core.io.mesh import signed_volume

    t0 = time.perf_counter()
    source = manifold_of(vertices, faces)
    blo, bhi = _box_of(nominal_parts)
    lo, hi = np.minimum(vertices.min(axis=0), blo), np.maximum(vertices.max(axis=0), bhi)
    pad = 0.1 * float(np.linalg.norm(hi - lo))
    regions = region_manifolds(model, lo - pad, hi + pad, clearance)
    t1 = time.perf_counter()
    pieces: list[mf.Manifold] = []
    if clearance > 0:
        pieces = [source ^ g for g in regions]
    else:
        rest = source
        for g in regions[:-1]:
            inside, rest = rest.split(g)
            pieces.append(inside)
        pieces.append(rest)
    t2 = time.perf_counter()
    groups: list[list[mf.Manifold]] = [[] for _ in pieces]
    moved = []
    brep: list = []  # the nominal parts' PartMesh, tessellated by _owner only when an island needs them
    sliver = SLIVER_REL * source.volume()
    slivers = 0
    for i, piece in enumerate(pieces):
        comps, dropped = _solids(piece, sliver)
        slivers += dropped
        if not comps:
            raise RuntimeError(f"part {i + 1} gets no material from the full mesh")
        groups[i].append(comps[0])
        for c in comps[1:]:
            q, ov = _owner(c, nominal_parts, brep)
            groups[q].append(c)
            if q != i:
                moved.append({"from_part": i + 1, "to_part": q + 1, "volume": float(c.volume()), "overlap": ov})
    parts_v, parts_f, vols, shells = [], [], [], []
    for i, g in enumerate(groups):
        m, dropped = _one_solid(g, i, sliver)
        slivers += dropped
        v, f = triangles_of(m)
        parts_v.append(v)
        parts_f.append(f)
        vols.append(signed_volume(v, f))
        shells.append(len(m.decompose()))
    src_vol = signed_volume(vertices, faces)
    t3 = time.perf_counter()
    return MeshParts(
        parts_v,
        parts_f,
        src_vol,
        vols,
        shells,
        (sum(vols) - src_vol) / src_vol,
        moved,
        slivers,
        {"regions": t1 - t0, "cut": t2 - t1, "islands": t3 - t2},
    )


def mesh_outputs(
    full_mesh: tuple[np.ndarray, np.ndarray], real, shape_info: dict[str, Any], clearance: float, fillet: float
) -> tuple[MeshParts | None, dict[str, Any]]:
    """The pipeline's mesh outputs for a mesh input: (MeshParts or None, the design.json record).

    The STEP's deviation from the mesh (core.io.mesh_deviation) is reported either way.  With fillets
    (or milling rounds) the B-rep's rounds are not in the regions G_i, so the mesh outputs stay the
    tessellated B-rep parts (None here) and the record says so; likewise when the cut itself fails.
    """
    mesh_info = shape_info.get("mesh") or {}
    rec: dict[str, Any] = {
        "step_source": "simplified" if mesh_info.get("decimated") else "full mesh",
        "simplifier": mesh_info.get("simplifier") or None,
        "deviation": mesh_info.get("deviation"),
    }
    milled = bool((getattr(real, "checks", None) or {}).get("milling"))
    if fillet > 0 or milled:
        rec.update(resolution="tessellated B-rep", why="the fillets/rounds exist only on the B-rep parts")
        return None, rec
    try:
        parts = cut_full_mesh(full_mesh[0], full_mesh[1], real.model, list(real.nominal_parts), clearance)
    except RuntimeError as exc:  # a failed boolean leaves the verified B-rep parts: write those, say why
        rec.update(resolution="tessellated B-rep", why=f"the full-resolution cut failed: {exc}")
        return None, rec
    rec.update(parts.to_dict())
    return parts, rec
