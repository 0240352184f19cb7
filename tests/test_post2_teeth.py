"""Issue 10 item 7, "no tooth narrower than 2R in cnc3 mode", on the corner post with two beams (joint_post2,
R 3, C 0.2), measured on the parts read back from assembly.step by a caliper that shares nothing with the
design's own measure (core.fabrication.faces: convex hulls of the B-rep faces' planar overlaps).

The caliper: for each plane where a face of one part faces a face of another across at most C, mesh sections
(trimesh) just behind and just ahead of both faces give, on a 0.1 mm raster, the points where both parts have a
face there; each connected contact region's width is the diameter of the largest disc it holds (Euclidean
distance transform).  A face split in pieces is one region here; a narrow strip is narrow here.  Curved
contacts (a round in its mate, C apart) are not teeth and not measured (nor by the design: section 15).
"""

from __future__ import annotations

import contextlib
import io
import json

import build123d as bd
import numpy as np
import pytest
import trimesh
from scipy import ndimage

from core.cli import main

R, C = 3.0, 0.2
STEP = 0.1  # mm: the caliper's raster
EPS = 0.02  # mm: the sections just behind / ahead of a face (below C / 2, above the STEP's round-off)
MIN_AREA = 0.5  # mm^2: smaller raster blobs are noise at the faces' edges (the old 3 x 3 spandrel is 1.9 mm^2)


def _mesh(solid) -> trimesh.Trimesh:
    verts, tris = solid.tessellate(0.01, 0.1)
    mesh = trimesh.Trimesh([tuple(v) for v in verts], tris)
    mesh.fix_normals()
    return mesh


def _planes(solid) -> list[tuple[np.ndarray, float]]:
    """(unit outward normal, offset n . p) of every planar face."""
    out = []
    for f in solid.faces():
        if f.geom_type == bd.GeomType.PLANE:
            n = np.array(tuple(f.normal_at(f.center())))
            out.append((n, float(n @ np.array(tuple(f.center())))))
    return out


def _frame(n: np.ndarray) -> np.ndarray:
    """A 4 x 4 transform taking model points to a frame whose z axis is n."""
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    m = np.eye(4)
    m[:3, :3] = np.array([e1, np.cross(n, e1), n])
    return m


def _inside(mesh: trimesh.Trimesh, n: np.ndarray, offset: float, to_2d: np.ndarray, u, v) -> np.ndarray:
    """Raster points (u (nu,), v (nv,) in the frame's x, y) inside the solid's section by the plane
    n . p = offset: a scanline fill of the mesh's section segments (even-odd crossings along +x)."""
    segs = trimesh.intersections.mesh_plane(mesh, n, offset * n)
    inside = np.zeros((len(u), len(v)), dtype=bool)
    if len(segs) == 0:
        return inside
    flat = segs @ to_2d[:2, :3].T  # (k, 2 ends, 2)
    (u1, v1), (u2, v2) = flat[:, 0].T, flat[:, 1].T
    for col, y in enumerate(v):
        hit = (v1 <= y) != (v2 <= y)  # the segment straddles the scanline (half-open: ends counted once)
        if not np.any(hit):
            continue
        cross = np.sort(u1[hit] + (y - v1[hit]) * (u2[hit] - u1[hit]) / (v2[hit] - v1[hit]))
        inside[:, col] = (len(cross) - np.searchsorted(cross, u)) % 2 == 1
    return inside


def _face_mask(mesh, n, offset, to_2d, u, v) -> np.ndarray:
    """Raster points where the solid has a face with outward normal n on the plane n . p = offset."""
    return _inside(mesh, n, offset - EPS, to_2d, u, v) & ~_inside(mesh, n, offset + EPS, to_2d, u, v)


def contact_widths(a, b, gap: float) -> list[tuple[float, float]]:
    """(width mm, area mm^2) of each planar contact region between solids a and b (faces facing each other
    across at most gap + 1e-6 mm), by the raster caliper (module docstring)."""
    ma, mb = _mesh(a), _mesh(b)
    box_a, box_b = a.bounding_box(), b.bounding_box()
    lo = np.maximum(tuple(box_a.min), tuple(box_b.min)) - 1.0
    hi = np.minimum(tuple(box_a.max), tuple(box_b.max)) + 1.0
    planes = {}  # one raster per plane: a face split in pieces is measured whole
    for n, da in _planes(a):
        for m, db in _planes(b):
            g = -db - da  # b's face lies at n . p = da + g
            if n @ m < -1 + 1e-9 and -1e-6 <= g <= gap + 1e-6:
                planes.setdefault((tuple(np.round(n, 9)), round(da, 6), round(g, 6)), (n, da, g))
    out = []
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for n, da, g in planes.values():
        to_2d = _frame(n)
        uv = corners @ to_2d[:2, :3].T
        u = np.arange(uv[:, 0].min(), uv[:, 0].max() + STEP, STEP)
        v = np.arange(uv[:, 1].min(), uv[:, 1].max() + STEP, STEP)
        mask = _face_mask(ma, n, da, to_2d, u, v) & _face_mask(mb, -n, -(da + g), to_2d, u, v)
        labels, count = ndimage.label(np.pad(mask, 1), structure=np.ones((3, 3)))
        depth = ndimage.distance_transform_edt(labels > 0) * STEP
        for k in range(1, count + 1):
            area = float(np.sum(labels == k)) * STEP**2
            if area >= MIN_AREA:
                out.append((2.0 * float(depth[labels == k].max()), area))
    return out


def test_caliper_measures_a_strip_by_hand():
    """Two 20 mm blocks, one with a 2 mm wide ridge that meets the other across 0.2 mm; then a 10 mm one."""
    base = bd.Solid.make_box(20, 20, 10)
    for width in (2.0, 10.0):
        ridge = base.fuse(bd.Solid.make_box(width, 20, 5).moved(bd.Location((4, 0, 10)))).clean()
        lid = bd.Solid.make_box(20, 20, 5).moved(bd.Location((0, 0, 15.2)))
        found = contact_widths(ridge, lid, C)
        assert len(found) == 1
        w, area = found[0]
        assert abs(w - width) <= 2 * STEP and abs(area - 20 * width) <= 0.05 * 20 * width, (w, area)


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    out = tmp_path_factory.mktemp("post2") / "out"
    argv = ["design", "joint_post2", "--process", "cnc3", "--tool-radius", str(R), "--clearance", str(C)]
    with contextlib.redirect_stdout(io.StringIO()):
        assert main([*argv, "--out", str(out)]) == 0
    record = json.loads((out / "design.json").read_text())
    solids = list(bd.import_step(str(out / "assembly.step")).solids())
    post = max(solids, key=lambda s: s.volume)
    beams = [max((s for s in solids if s is not post), key=lambda s: float(s.center().X)), None]
    beams[1] = next(s for s in solids if s is not post and s is not beams[0])
    return record, [post, *beams]


def test_post2_contact_regions_are_at_least_2r_wide(designed):
    record, parts = designed
    assert record["valid"] and record["machining"]["ok"], record["reason"]
    rows = {tuple(m["parts"]): m for m in record["holding"]["interfaces"]}
    for i, j in ((1, 2), (1, 3), (2, 3)):
        found = contact_widths(parts[i - 1], parts[j - 1], C)
        assert found, (i, j)
        narrowest = min(w for w, _ in found)
        assert narrowest >= 2 * R, f"parts {i}-{j}: a contact region {narrowest:.2f} mm wide"
        # the caliper sees the contacts the design reports (its planar contact area, within 3 %)
        area = sum(a for _, a in found)
        assert abs(area - rows[(i, j)]["area"]) <= 0.03 * rows[(i, j)]["area"], (i, j, area, rows[(i, j)]["area"])
    assert record["holding"]["min_section_width"] >= 2 * R


def test_post2_beams_leave_the_mouth_with_rounded_arrises(designed):
    """By hand: outside the post (its face x = 60) beam x is its 80 mm section with four R rounds to its end
    (x = 180); the record's removed volume is those rounds' on both beams, from the grown post's face (60 + C)."""
    record, parts = designed
    corner = 4 * (1 - np.pi / 4) * R**2  # the four spandrels of one section (mm^2)
    outside = parts[1].intersect(bd.Solid.make_box(150, 200, 300).moved(bd.Location((61, -100, 0))))
    want = (80.0**2 - corner) * (180 - 61)
    volume = sum(s.volume for s in outside.solids())
    assert abs(volume - want) <= 1e-6 * want, (volume, want)
    removed = record["machining"]["volumes"]["removed_by_rounds_and_dogbones"]
    assert abs(removed - 2 * corner * (180 - 60 - C)) <= 1e-3 * removed, removed
