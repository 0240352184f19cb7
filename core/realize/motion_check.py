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

import build123d as bd
import numpy as np

from core.geometry.tessellation import part_meshes


def _boxes_meet(va: np.ndarray, vb: np.ndarray, sa: np.ndarray, sb: np.ndarray) -> bool:
    lo_a, hi_a = va.min(axis=0) + sa, va.max(axis=0) + sa
    lo_b, hi_b = vb.min(axis=0) + sb, vb.max(axis=0) + sb
    return bool(np.all(lo_a <= hi_b) and np.all(lo_b <= hi_a))


def finite_motion(parts: list[bd.Shape], directions, n_samples: int = 6, rel_tol: float = 1e-5, meshes=None) -> dict:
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
    return {
        "ok": not collisions,
        "free_at_s": s_free,
        "free_distance": s_free * speed,
        "first_pair_free_at_s": min(free.values()),
        "pair_free_distance": {f"{a + 1}-{b + 1}": v * speed for (a, b), v in free.items()},
        "samples": n_samples,
        "pair_checks": checked,
        "max_common_volume": worst,
        "collisions": collisions,
        "method": "manifold3d meshes, deflection %.3g mm" % defl,
    }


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
        out.append(
            {
                "s": float(s),
                "contacts": int(len(b)),
                "dof": int(dof),
                "requested_in_null_space": along,
                "blocking": blocking,
                "unique": bool(unique),
            }
        )
    return out
