"""Finite-motion check (beyond the paper's first limitation): sample the disassembly path.

Part i moves by s * t_i (t_i its direction, with magnitude).  A pair (a, b) is free once a plane
normal to t_a - t_b separates them; from then on their gap only grows, so no later collision is
possible.  Before that, the common volume at sampled s must stay ~ 0.  The samples use
double-precision manifold3d meshes of the parts (milliseconds per boolean, where OCCT took
seconds on the torus): contacts are planar, so tessellation never creates false overlap there.
Lengths in mm, volumes in mm^3.
"""
from __future__ import annotations

import itertools
from typing import NamedTuple

import build123d as bd
import manifold3d as mf
import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.TopAbs import TopAbs_REVERSED
from OCP.TopLoc import TopLoc_Location

from core.realize.topology import raw_faces


def triangulate(part: bd.Shape, deflection: float, angle: float = 0.2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (n, 3), outward-oriented triangles (m, 3) and, per triangle, the index of its face in
    part.faces() (m,), from an OCCT mesh of the part (numpy)."""
    BRepMesh_IncrementalMesh(part.wrapped, deflection, False, angle, True)
    # plain Python lists, one numpy conversion at the end: mesh-made parts have thousands of
    # one-triangle faces, where per-face numpy arrays cost more than the nodes themselves
    pts: list[tuple[float, float, float]] = []
    ids: list[tuple[int, int, int]] = []
    owners: list[int] = []
    for index, face in enumerate(raw_faces(part)):
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        if tri is None:
            continue
        nodes = [tri.Node(k) for k in range(1, tri.NbNodes() + 1)]
        if not loc.IsIdentity():
            trsf = loc.Transformation()
            nodes = [p.Transformed(trsf) for p in nodes]
        base = len(pts) - 1  # OCCT numbers nodes from 1
        pts.extend((p.X(), p.Y(), p.Z()) for p in nodes)
        m = tri.NbTriangles()
        corners = [tri.Triangle(k).Get() for k in range(1, m + 1)]
        if face.Orientation() == TopAbs_REVERSED:
            ids.extend((base + a, base + c, base + b) for a, b, c in corners)
        else:
            ids.extend((base + a, base + b, base + c) for a, b, c in corners)
        owners.extend([index] * m)
    return (np.array(pts, dtype=float).reshape(-1, 3), np.array(ids, dtype=np.int64).reshape(-1, 3),
            np.array(owners, dtype=np.int64))


class PartMesh(NamedTuple):
    """A part's watertight tessellation (lengths in mm)."""
    manifold: mf.Manifold   # double-precision manifold3d mesh, for booleans and volumes
    vertices: np.ndarray    # (n, 3) merged across faces
    triangles: np.ndarray   # (m, 3) indices into vertices, outward-oriented
    face_ids: np.ndarray    # (m,) index of each triangle's face in part.faces()


def merged_tessellation(part: bd.Shape, deflection: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """triangulate() with the faces' copies of shared edge nodes merged (so adjacent triangles share
    vertex indices) and degenerate triangles dropped: vertices, triangles, face index per triangle."""
    v, t, owner = triangulate(part, deflection)
    key = np.round(v / (deflection * 1e-4)).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    verts, tris = v[first], inv.reshape(-1)[t]
    keep = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    return verts, tris[keep], owner[keep]


def to_manifold(part: bd.Shape, deflection: float) -> PartMesh:
    """A watertight double-precision mesh of the part; RuntimeError if the tessellation is not closed."""
    verts, tris, owner = merged_tessellation(part, deflection)
    m = mf.Manifold(mf.Mesh64(vert_properties=verts, tri_verts=tris.astype(np.uint64)))
    if m.status() != mf.Error.NoError:
        raise RuntimeError(f"part mesh is not watertight ({m.status()})")
    return PartMesh(m, verts, tris, owner)


def _boxes_meet(va: np.ndarray, vb: np.ndarray, sa: np.ndarray, sb: np.ndarray) -> bool:
    lo_a, hi_a = va.min(axis=0) + sa, va.max(axis=0) + sa
    lo_b, hi_b = vb.min(axis=0) + sb, vb.max(axis=0) + sb
    return bool(np.all(lo_a <= hi_b) and np.all(lo_b <= hi_a))


def part_meshes(parts: list[bd.Shape], rel_deflection: float = 1e-3) -> list[PartMesh]:
    """to_manifold for every part with one deflection relative to the largest part's diagonal."""
    diag = max(p.bounding_box(optimal=False).diagonal for p in parts)
    return [to_manifold(p, rel_deflection * diag) for p in parts]


def finite_motion(parts: list[bd.Shape], directions, n_samples: int = 6, rel_tol: float = 1e-5,
                  meshes=None) -> dict:
    """Collision volumes along the path and the displacement at which every pair is free.

    meshes: precomputed part_meshes(parts) (shared with the tiling check)."""
    d = np.asarray(directions, dtype=float)
    diag = max(p.bounding_box(optimal=False).diagonal for p in parts)
    defl = 1e-3 * diag
    if meshes is None:
        meshes = part_meshes(parts)
    free: dict[tuple[int, int], float] = {}
    for a, b in itertools.combinations(range(len(parts)), 2):
        rel = d[a] - d[b]
        n = rel / np.linalg.norm(rel)
        # a moves along +n relative to b: free when s |rel| >= max_b n.x - min_a n.x (+ mesh error)
        need = (meshes[b].vertices @ n).max() - (meshes[a].vertices @ n).min() + 2 * defl
        free[(a, b)] = max(0.0, float(need) / float(np.linalg.norm(rel)))
    s_free = max(free.values())
    vmin = min(m.manifold.volume() for m in meshes)
    worst, collisions, checked = 0.0, [], 0
    for k in range(1, n_samples + 1):
        s = s_free * k / (n_samples + 1)
        moved = [m.manifold.translate(tuple(s * d[i])) for i, m in enumerate(meshes)]
        for (a, b), sf in free.items():
            if s >= sf or not _boxes_meet(meshes[a].vertices, meshes[b].vertices, s * d[a], s * d[b]):
                continue
            checked += 1
            vol = float((moved[a] ^ moved[b]).volume())
            worst = max(worst, vol)
            if vol > rel_tol * vmin:
                collisions.append({"s": s, "pair": [a + 1, b + 1], "volume": vol})
    speed = float(np.linalg.norm(d, axis=1).max())
    return {"ok": not collisions, "free_at_s": s_free, "free_distance": s_free * speed,
            "first_pair_free_at_s": min(free.values()),
            "pair_free_distance": {f"{a + 1}-{b + 1}": v * speed for (a, b), v in free.items()},
            "samples": n_samples, "pair_checks": checked, "max_common_volume": worst,
            "collisions": collisions, "method": "manifold3d meshes, deflection %.3g mm" % defl}


def path_uniqueness(parts: list[bd.Shape], directions, s_values) -> list[dict]:
    """Along the path (parts moved by s * t_i), is the requested motion still the only one?

    After the first step the separating contacts are open and only the sliding walls touch; their
    contact matrix B must have a 1-dimensional null space spanned by the requested motion (every
    other motion would push into some wall or open it, and walls come in opposite pairs), and no
    contact may block.  Uses the project's contact detection and contact matrix (core.contacts,
    core.kinematics).  s_values: path parameters (mm per unit direction) to test.
    """
    from core.contacts.planar import detect_contacts
    from core.kinematics.lp import null_space, numerical_rank
    from core.kinematics.matrix import contact_matrix
    from core.kinematics.motion import requested_vector

    d = np.asarray(directions, dtype=float)
    out = []
    for s in s_values:
        moved = [p.moved(bd.Location(tuple(s * d[i]))) for i, p in enumerate(parts)]
        det = detect_contacts(moved)
        n = len(parts)
        if len(det.contacts.positions) == 0:
            out.append({"s": float(s), "contacts": 0, "unique": False, "reason": "no contact left"})
            continue
        cm = contact_matrix(det.contacts, n)
        b = cm.rows
        y_req = requested_vector(cm, d)
        y_req = y_req / np.linalg.norm(y_req)
        rank = numerical_rank(b)
        ns = null_space(b, b.shape[1])
        dof = b.shape[1] - rank
        along = float(np.linalg.norm(ns.T @ y_req)) if ns.size else 0.0
        blocking = int(np.sum(b @ y_req < -1e-6))
        unique = dof == 1 and along > 1 - 1e-6 and blocking == 0
        out.append({"s": float(s), "contacts": int(len(b)), "dof": int(dof), "requested_in_null_space": along,
                    "blocking": blocking, "unique": bool(unique)})
    return out
