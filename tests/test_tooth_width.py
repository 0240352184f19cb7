"""Every tooth >= 2R in cnc3 (issue 10 items 1 and 7), measured on the final B-rep by code that shares nothing
with the design: rays cast through the parts' own triangles across every pair of back-to-back tooth walls,
and the planar cut faces' widths by brute-force calipers.  A hand-built part with a 4 mm tooth is caught."""

from __future__ import annotations

import build123d as bd
import numpy as np
import pytest

R, C = 3.0, 0.2
TOL = 1e-3  # mm


def _mesh(solid: bd.Solid) -> tuple[np.ndarray, np.ndarray]:
    verts, tris = solid.tessellate(0.05, 0.2)
    return np.array([tuple(v) for v in verts]), np.array(tris, dtype=int)


def _first_hit(origin: np.ndarray, direction: np.ndarray, v: np.ndarray, t: np.ndarray) -> tuple[float, int]:
    """Distance and triangle index of the first crossing of the ray with the triangles (Moller-Trumbore)."""
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    e1, e2 = b - a, c - a
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    w = (q @ direction) * inv
    dist = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= -1e-9) & (w >= -1e-9) & (u + w <= 1 + 1e-9) & (dist > 1e-6)
    if not hit.any():
        return np.inf, -1
    k = int(np.argmin(np.where(hit, dist, np.inf)))
    return float(dist[k]), k


def _planar_faces(solid: bd.Solid):
    """(face, unit outward normal, triangle centroids) of every planar face."""
    out = []
    for f in solid.faces():
        if f.geom_type != bd.GeomType.PLANE:
            continue
        n = np.array(tuple(f.normal_at(f.center())))
        fv, ft = f.tessellate(0.05, 0.2)
        pts = np.array([tuple(x) for x in fv])
        out.append((f, n / np.linalg.norm(n), pts[np.array(ft, dtype=int)].mean(axis=1)))
    return out


def tooth_widths(solid: bd.Solid, axis: np.ndarray) -> list[float]:
    """Material widths (mm) across the part's teeth: from samples on every planar wall (normal perpendicular
    to the interface normal `axis`), the ray inward to where it leaves the part, kept where it leaves through
    a parallel wall facing the other way (the tooth's other side)."""
    v, t = _mesh(solid)
    tri_n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    tri_n /= np.maximum(np.linalg.norm(tri_n, axis=1, keepdims=True), 1e-300)
    widths = []
    for _f, n, samples in _planar_faces(solid):
        if abs(float(n @ axis)) > 1e-6:
            continue
        for p in samples:
            d, k = _first_hit(p - 1e-7 * n, -n, v, t)
            if k >= 0 and float(tri_n[k] @ n) < -1 + 1e-6:  # leaves through a wall facing -n: across a tooth
                widths.append(d)
    return widths


def face_width(face: bd.Face, normal: np.ndarray) -> float:
    """The smallest width (mm) of a planar face's vertices over 1800 directions in its plane (calipers)."""
    fv, _ = face.tessellate(0.05, 0.2)
    pts = np.array([tuple(x) for x in fv])
    a = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(normal, a)
    ang = np.linspace(0.0, np.pi, 1800, endpoint=False)
    dirs = np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b
    proj = pts @ dirs.T
    return float((proj.max(axis=0) - proj.min(axis=0)).min())


def _on_input(face: bd.Face, normal: np.ndarray, bounds: set[tuple[int, float]]) -> bool:
    """Is the planar face on the members' own surface (axis-aligned boxes: a box side's plane)?"""
    k = int(np.argmax(np.abs(normal)))
    c = tuple(face.center())[k]
    return abs(abs(normal[k]) - 1) < 1e-9 and any(kk == k and abs(c - x) < 1e-6 for kk, x in bounds)


def cut_face_widths(solid: bd.Solid, axis: np.ndarray, bounds) -> list[float]:
    """Widths of the planar cut faces that are tooth walls (normal perpendicular to axis) or floors and caps
    (normal along axis), excluding the big interface plane's faces (wider than 10 x 2R anyway)."""
    out = []
    for f, n, _ in _planar_faces(solid):
        if _on_input(f, n, bounds):
            continue
        if abs(float(n @ axis)) < 1e-6 or abs(abs(float(n @ axis)) - 1) < 1e-6:
            out.append(face_width(f, n))
    return out


@pytest.fixture(scope="module")
def joint_l():
    import core
    from core.joints.gallery import joint_l as members

    res = core.design(members(), process="cnc3", tool_radius=R, clearance=C)
    assert res.valid and res.machining is not None and res.machining.ok, res.reason
    d = np.asarray(res.directions, float)
    axis = d[0] / np.linalg.norm(d[0]) - d[1] / np.linalg.norm(d[1])
    return res, axis / np.linalg.norm(axis)


L_BOUNDS = {(0, 0.0), (0, 300.0), (0, 60.0), (1, 0.0), (1, 60.0), (1, 300.0), (2, 0.0), (2, 60.0)}


def test_joint_l_teeth_are_2r_wide_on_the_brep(joint_l):
    res, axis = joint_l
    widths = [w for p in res.parts for w in tooth_widths(p, axis)]
    assert len(widths) > 20  # both teeth's walls are sampled
    assert min(widths) >= 2 * R - TOL, min(widths)


def test_joint_l_cut_faces_and_contacts_are_2r_wide(joint_l):
    res, axis = joint_l
    widths = [w for p in res.parts for w in cut_face_widths(p, axis, L_BOUNDS)]
    assert len(widths) >= 8  # the teeth's walls, the pockets' walls
    assert min(widths) >= 2 * R - TOL, sorted(widths)[:4]
    # the design's own report agrees: no contact region narrower than 2R (was 2.04 mm: a cap sliver)
    assert res.record["holding"]["min_section_width"] >= 2 * R - TOL


def test_a_narrow_tooth_is_caught():
    """A 40 x 40 x 20 block with a 4 mm x 20 mm x 10 mm tooth on top (sweep +z): 4 mm < 2R across it."""
    block = bd.Solid.make_box(40, 40, 20)
    tooth = bd.Solid.make_box(4, 20, 10).moved(bd.Location((18, 10, 20)))
    part = block.fuse(tooth).clean()
    part = part if isinstance(part, bd.Solid) else part.solids()[0]
    axis = np.array([0.0, 0.0, 1.0])
    widths = tooth_widths(part, axis)
    assert min(widths) == pytest.approx(4.0, abs=1e-6)
    bounds = {(0, 0.0), (0, 40.0), (1, 0.0), (1, 40.0), (2, 0.0)}  # the block's sides: the tooth's are cut
    assert min(cut_face_widths(part, axis, bounds)) == pytest.approx(4.0, abs=1e-3)


def test_a_bad_min_tooth_width_is_one_input_error():
    from core.errors import InputError
    from core.kinematic_design.kinematic import design_kinematic

    with pytest.raises(InputError, match="min_tooth_width must be a finite length >= 0 mm"):
        design_kinematic(bd.Solid.make_box(10, 10, 10), 3, min_tooth_width=-1.0)
