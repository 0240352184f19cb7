"""Issue 10 items 3-4: the cabinet corner designs in cnc3 (R 3, C 0.2) at the default tau, its thin share
measured here with trimesh, and the corner post's interfaces lie on the members' own faces (read from the
final B-rep, not from the design code)."""

from __future__ import annotations

import itertools

import build123d as bd
import numpy as np
import pytest

import core
from core.fabrication.cnc3 import check_assembly
import trimesh

from core.joints.gallery import GALLERY

R, C = 3.0, 0.2
PLANE_TOL = 1e-6  # mm: a contact plane coincides with a member's face plane


def _planes(solid) -> list[tuple[np.ndarray, float]]:
    """(unit outward normal, offset n . p in mm) of every planar face of a solid."""
    out = []
    for f in solid.faces():
        if f.geom_type != bd.GeomType.PLANE:
            continue
        n = np.array(tuple(f.normal_at(f.center())))
        out.append((f, n, float(n @ np.array(tuple(f.center())))))
    return out


def _contacts(a, b) -> list[tuple[np.ndarray, float, bd.Face]]:
    """The planar faces of a and b that touch: opposite normals, one plane, overlapping area > 1e-3 mm²;
    (normal of a's face, its offset, the shared face)."""
    out = []
    for (fa, na, da), (fb, nb, db) in itertools.product(_planes(a), _planes(b)):
        if na @ nb > -1 + 1e-9 or abs(da + db) > PLANE_TOL:
            continue
        common = fa.intersect(fb)
        faces = common.faces() if common is not None else []
        if sum(f.area for f in faces) > 1e-3:
            out.append((na, da, faces[0]))
    return out


def _on_member_face(n: np.ndarray, d: float, members) -> bool:
    return any(
        abs(abs(n @ m) - 1) < 1e-9 and abs(d - np.sign(n @ m) * e) < PLANE_TOL
        for mem in members
        for _, m, e in _planes(mem.solid)
    )


def test_corner_post_interfaces_lie_on_member_faces():
    members = GALLERY["joint_post2"]()
    result = core.design(members, process="cnc3", tool_radius=R)  # no clearance: the contacts are exact
    assert result.valid, result.reason
    assert result.record["kinematic"]["housed"] and result.record["machining"]["ok"]
    post, beams = result.parts[0], result.parts[1:]
    normals = [m for mem in members for _, m, _ in _planes(mem.solid)]
    for beam in beams:
        touching = _contacts(post, beam)
        assert touching, "each beam bears on the post"
        # no diagonal contact between a beam and the post: every one is parallel to a member's face ...
        assert all(any(abs(abs(n @ m) - 1) < 1e-9 for m in normals) for n, _, _ in touching)
        # ... and lies on a member's face plane, except the post's block behind the housings (side tau,
        # which keeps the beams' ends square instead of 45 degree wedges): at most 2 x tau x 80 mm of it
        on = sum(f.area for n, d, f in touching if _on_member_face(n, d, members))
        off = sum(f.area for n, d, f in touching if not _on_member_face(n, d, members))
        tau = result.record["thin_material"]["tau"]
        assert off <= 2 * tau * 80 + 1e-6 and on >= 10 * off, (on, off)
    # the beams meet only inside the post (the mitre and its key, the lock)
    lock = _contacts(beams[0], beams[1])
    assert lock
    bb = members[0].solid.bounding_box()
    for _, _, face in lock:
        c = face.center()
        assert bb.min.X - 1e-6 <= c.X <= bb.max.X + 1e-6 and bb.min.Y - 1e-6 <= c.Y <= bb.max.Y + 1e-6


def test_member_face_test_sees_a_diagonal_contact():
    """The contact test itself: two halves of a block cut on its diagonal touch off every face plane."""
    block = bd.Solid.make_box(60, 60, 60)
    half = bd.Solid.make_box(200, 200, 200, bd.Plane(origin=(0, 0, -50), x_dir=(1, 1, 0), z_dir=(1, -1, 0)))
    a, b = block.intersect(half), block.cut(half)
    touching = _contacts(a, b)
    assert len(touching) == 1
    n, d, _ = touching[0]
    assert not _on_member_face(n, d, [type("M", (), {"solid": block})()])
    np.testing.assert_allclose(np.abs(n), [2**-0.5, 2**-0.5, 0], atol=1e-9)


def _thin_share(solid, tau: float, samples: int = 4000) -> float:
    """Share of the solid's area thinner than tau (mm), measured with trimesh alone: area-weighted samples on
    OCCT's triangles, a ray from each along its triangle's inward normal, thin when the opposite surface is
    nearer than tau."""
    verts, tris = solid.tessellate(1e-3 * solid.bounding_box().diagonal)
    mesh = trimesh.Trimesh([tuple(v) for v in verts], tris)
    mesh.fix_normals()  # outward, whatever the triangle order
    points, face = trimesh.sample.sample_surface(mesh, samples, seed=1)
    inward = -mesh.face_normals[face]
    start = points + 1e-6 * solid.bounding_box().diagonal * inward
    hit, ray, where = mesh.ray.intersects_id(start, inward, multiple_hits=False, return_locations=True)
    depth = np.full(samples, np.inf)
    depth[ray] = np.linalg.norm(where - points[ray], axis=1)
    return float(np.mean(depth < tau))


def test_cabinet_corner_designs_in_cnc3_at_the_default_tau():
    """tau = 2 % of the 660 mm diagonal = 13.2 mm, more than the 18 mm boards' tongues and walls can hold:
    the lock's tongues are sized by the tool (6.4 mm: 2R + C plus C) and the thin share judges the parts (the
    old sizing, by tau, refused the board joint).  The share, measured here, stays within the input's + 2
    points, and is not zero: the tongues and mitres really are thinner than tau."""
    members = GALLERY["joint_cabinet"]()
    result = core.design(members, process="cnc3", tool_radius=R, clearance=C)
    assert result.valid, result.reason
    rec = result.record
    tau = rec["thin_material"]["tau"]
    diag = members[0].solid.fuse(members[1].solid, members[2].solid).bounding_box().diagonal
    assert tau == pytest.approx(0.02 * diag) and tau > 13
    assert rec["kinematic"]["partition"] == "board joint"
    assert rec["kinematic"]["min_feature_mm"] == pytest.approx(2 * R + 2 * C)
    assert all(t["width_mm"] >= 2 * R + C for t in rec["kinematic"]["teeth"])
    # the thin rule, measured independently: the input (18 mm boards) has no area thinner than tau
    assert max(_thin_share(m.solid, tau) for m in members) == 0.0
    shares = [_thin_share(p, tau) for p in result.parts]
    assert all(0.0 < s <= 0.02 for s in shares), shares
    reported = [p["share"] for p in rec["thin_material"]["parts"]]
    np.testing.assert_allclose(shares, reported, atol=0.006)  # 2000 + 4000 samples of ~1 %: s.e. < 0.3 points
    setups = [p["machining"]["setups"] for p in rec["parts"]]
    assert all(1 <= len(s) <= 3 for s in setups)
    # the independent checker on the final parts (rounds, clearance) in the recorded setups
    report = check_assembly(result.parts, result.shape, setups, R, clearance=C)
    assert report.ok, report.to_dict()
    again = core.verify(result.parts, directions=result.directions, gap=C, curved=False)
    assert again.unique_coordinate_motion, again.reason
